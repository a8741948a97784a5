"""The bench's own flights print no pre-flight findings (``formation bench``); nothing is timed here."""

import dataclasses
import io
import sys

from testbed.flight.run import run_scenario
from testbed.studies.bench import PREFLIGHT_PREFIX, _DropPreflightLines, _fly, without_preflight_lines
from testbed.studies.formation_generator import generate_formation


def test_the_filter_drops_preflight_lines_and_passes_every_other_line():
    target = io.StringIO()
    stream = _DropPreflightLines(target)
    # as print writes: the text, then its end, in separate calls; and lines split across writes
    for piece in ("formation preflight: risky transit: followers 1-4", "\n", "a warn", "ing\nformation pre"):
        stream.write(piece)
    stream.write("flight: risky envelope: followers 2, 3\nlast, no newline")
    assert target.getvalue() == "a warning\n"
    stream.flush()
    assert target.getvalue() == "a warning\nlast, no newline"


def test_without_preflight_lines_keeps_the_rest_of_stderr(capsys):
    with without_preflight_lines():
        print(f"{PREFLIGHT_PREFIX}risky transit: followers 1-16", file=sys.stderr)
        print("RuntimeWarning: something else", file=sys.stderr)
    assert capsys.readouterr().err == "RuntimeWarning: something else\n"


def test_a_short_bench_flight_prints_no_findings_where_a_plain_run_does(capsys):
    # 4 generated followers flown 0.05 s: every one is still on its way (risky transit), as in the bench's flights
    short = dataclasses.replace(generate_formation(4, seed=0), duration_s=0.05)
    plain = run_scenario(short, plant="simplified", out_dir=None, plots=False)
    err = capsys.readouterr().err
    assert f"{PREFLIGHT_PREFIX}risky transit: followers 1-4" in err, err
    quiet = _fly(short, plant="simplified", out_dir=None, plots=False)
    assert PREFLIGHT_PREFIX not in capsys.readouterr().err
    assert [f.code for f in quiet.plan.risky] == [f.code for f in plain.plan.risky] != []  # kept in the plan
