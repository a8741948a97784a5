"""The command line's error policy (docs/errors.md), in process: a user's mistake or a hostile environment is
one line on stderr naming what and where, with the documented exit code, and never a traceback (an
exception escaping ``main`` fails these tests)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from testbed.cli.main import EXIT_BAD_INPUT, EXIT_FAILED, main

ROOT = Path(__file__).resolve().parents[4]
PAPER = ROOT / "scenarios" / "paper_diamond.yaml"
SMALL = """name: small
duration_s: 2.0
followers:
  - {position_m: [-8.0, -8.0], slot_m: [2.5, -5.0]}
  - {position_m: [-10.0, 4.0], slot_m: [2.5, 5.0]}
"""


def cli(capsys, *argv: str) -> tuple[int, str]:
    """(exit code, stderr) of ``formation argv``; argparse's own refusals arrive as SystemExit."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = int(exc.code or 0)
    return code, capsys.readouterr().err


def one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if not line.startswith("formation preflight:")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def files(tmp_path):
    small = tmp_path / "small.yaml"
    small.write_text(SMALL)
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    return tmp_path, small, a_file


def test_bad_scenario_files_are_refused_in_one_line(capsys, files):
    tmp, _, _ = files
    nested = tmp / "nested.yaml"
    nested.write_text("name: x\nfollowers: " + "[" * 3000 + "]" * 3000 + "\n")
    digits = tmp / "digits.yaml"
    digits.write_text(SMALL.replace("duration_s: 2.0", "duration_s: " + "9" * 400))
    huge = tmp / "huge.yaml"
    huge.write_text(SMALL.replace("duration_s: 2.0", "leader: {velocity_mps: [30.0, 1.0e+308]}"))
    for path, text in (
        (nested, "nested deeper than"),
        (digits, "duration_s = 9999"),
        (huge, "leader.velocity_mps[1] = 1e+308: must be a finite number of magnitude at most 1e+09"),
        ("/dev/zero", "character device"),
        (tmp, "it is a folder"),
        (tmp / "missing.yaml", "No such file"),
    ):
        code, err = cli(capsys, "check", path)
        assert code == EXIT_BAD_INPUT and text in one_line(err), err


def test_a_leader_sine_too_large_is_named_as_the_sine(capsys, files):
    tmp, _, _ = files
    s = tmp / "sine.yaml"
    s.write_text(SMALL + "leader: {sine_amplitude_mps: [0.0, 100.0]}\n")
    code, err = cli(capsys, "check", s)
    assert code == EXIT_BAD_INPUT and "leader.sine_amplitude_mps = [0.0, 100.0]" in one_line(err)


def test_output_locations_are_checked_before_the_flight(capsys, files):
    tmp, small, a_file = files
    for out, text in (
        (a_file, "exists and is a file, not a folder"),
        ("/dev/null", "is a device"),
        (a_file / "sub", "is a file, not a folder"),
        (tmp / ("a" * 300), "the filesystem allows at most"),
    ):
        code, err = cli(capsys, "run", small, "--plant", "simplified", "--no-plots", "--out", out)
        assert code == EXIT_BAD_INPUT and text in one_line(err), err
    code, err = cli(capsys, "bench", "--json", tmp)
    assert code == EXIT_BAD_INPUT and "is a folder, not a file" in one_line(err)
    code, err = cli(capsys, "response", "--out", a_file, "--plant", "simplified")
    assert code == EXIT_BAD_INPUT and "not a folder" in one_line(err)
    code, err = cli(capsys, "suite", "--export", "/dev/null")
    assert code == EXIT_BAD_INPUT and "--export = '/dev/null': exists and is a device" in one_line(err)


def test_numbers_beyond_what_the_command_can_fly_are_refused(capsys, files):
    tmp, small, _ = files
    code, err = cli(capsys, "response", "--amplitude", "1e9", "--plant", "simplified", "--out", tmp / "r")
    assert code == EXIT_BAD_INPUT and "a doublet of at most 0.8 rad" in one_line(err)
    code, err = cli(capsys, "run", small, "--plant", "simplified", "--duration", "1e-300", "--out", tmp / "o")
    assert code == EXIT_BAD_INPUT and "at least one control tick" in one_line(err)
    code, err = cli(capsys, "run", small, "--plant", "simplified", "--seed", str(2**63), "--out", tmp / "o")
    assert code == EXIT_BAD_INPUT and "must be an integer <= 2^63 - 1" in one_line(err)
    for argv in (("bench", "--json", ""), ("run", small, "--out", ""), ("suite", "--export", " ")):
        code, err = cli(capsys, *argv)  # an empty path is refused, not read as "no path" (bench would run)
        assert code == EXIT_BAD_INPUT and "must name a path" in one_line(err)


def test_command_line_overrides_get_the_checks_of_the_file_fields(capsys, files):
    tmp, small, _ = files
    code, err = cli(capsys, "run", small, "--plant", "simplified", "--seed", "-1", "--out", tmp / "o")
    assert code == EXIT_BAD_INPUT and "seed = -1: must be an integer >= 0" in one_line(err)
    code, err = cli(capsys, "run", small, "--plant", "simplified", "--duration", "5000", "--out", tmp / "o")
    assert code == EXIT_BAD_INPUT and "duration_s = 5000.0" in one_line(err)
    # the leader's path over the longer flight is checked too: this climb stays above ground for 2 s only
    low = tmp / "low.yaml"
    low.write_text(SMALL + "origin_altitude_m: 20.0\nleader: {velocity_mps: [30.0, -2.0]}\n")
    assert cli(capsys, "check", low)[0] != EXIT_BAD_INPUT
    code, err = cli(capsys, "run", low, "--plant", "simplified", "--duration", "60", "--out", tmp / "o")
    assert code == EXIT_BAD_INPUT and "above envelope.altitude_min_m" in one_line(err)


def test_trim_refuses_what_it_cannot_trim(capsys):
    code, err = cli(capsys, "trim", "--airspeed", "1e308", "--plant", "simplified")
    assert code == EXIT_BAD_INPUT and "airspeed = 1e+308 m/s" in one_line(err)
    code, err = cli(capsys, "trim", "--airspeed", "49", "--gamma-deg", "-45", "--plant", "simplified")
    assert code == EXIT_FAILED and "no trim at V = 49 m/s" in one_line(err)


def test_a_start_that_cannot_be_trimmed_names_the_followers_fields(capsys, files):
    tmp, _, _ = files
    s = tmp / "notrim.yaml"
    s.write_text(SMALL.replace("slot_m: [2.5, 5.0]}", "slot_m: [2.5, 5.0], airspeed_mps: 49.0, gamma_rad: -0.79}"))
    code, err = cli(capsys, "run", s, "--plant", "simplified", "--no-plots", "--out", tmp / "o")
    line = one_line(err)
    assert code == EXIT_BAD_INPUT and "followers[1]: airspeed_mps = 49, gamma_rad = -0.79" in line
    assert "cannot be trimmed" in line


def test_analyze_refuses_what_is_not_a_log_and_broken_files_beside_it(capsys, files):
    tmp, small, _ = files
    for path, text in ((tmp, "it is a folder"), ("/dev/null", "character device"), (tmp / "no.csv", "No such file")):
        code, err = cli(capsys, "analyze", path, "--no-plots")
        assert code == EXIT_BAD_INPUT and text in one_line(err), err
    run = tmp / "run"
    assert cli(capsys, "run", small, "--plant", "simplified", "--no-plots", "--out", run)[0] == 0
    log = run / "log.csv"
    resolved = (run / "scenario.resolved.yaml").read_text()
    for name, text, why in (
        ("summary.json", "{not json", "not valid JSON"),
        ("summary.json", "[1, 2]", "must hold one mapping, not list"),
        ("summary.json", json.dumps({"wall_time_s": "soon"}), "wall_time_s = 'soon': must be a finite number"),
        ("scenario.resolved.yaml", "- a list\n", "must hold one mapping, not list"),
        ("scenario.resolved.yaml", "collision_radius_m: fast\n", "collision_radius_m = 'fast'"),
    ):
        (run / name).write_text(text)
        code, err = cli(capsys, "analyze", log, "--no-plots")
        assert code == EXIT_BAD_INPUT and why in one_line(err) and name in err, (name, err)
        (run / "summary.json").write_text("{}")
        (run / "scenario.resolved.yaml").write_text(resolved)
    bad = tmp / "bad.csv"
    bad.write_text(log.read_text().replace("\n", "\nx,y,z\n", 1))
    code, err = cli(capsys, "analyze", bad, "--no-plots")
    assert code == EXIT_BAD_INPUT and "bad.csv" in one_line(err)


def test_a_rerun_into_an_earlier_runs_folder_holds_one_run(capsys, files):
    tmp, small, _ = files
    out = tmp / "run"
    assert cli(capsys, "run", small, "--plant", "simplified", "--no-plots", "--out", out)[0] == 0
    first = json.loads((out / "summary.json").read_text())
    assert first["files"] == ["log.csv", "scenario.resolved.yaml", "summary.json"]
    (out / "notes.txt").write_text("mine")
    failing = tmp / "notrim.yaml"
    failing.write_text(
        SMALL.replace("slot_m: [2.5, 5.0]}", "slot_m: [2.5, 5.0], airspeed_mps: 49.0, gamma_rad: -0.79}")
    )
    assert cli(capsys, "run", failing, "--plant", "simplified", "--no-plots", "--out", out)[0] == EXIT_BAD_INPUT
    # a run lists its own files only, so the user's file beside them is not the run's
    assert cli(capsys, "run", small, "--plant", "simplified", "--no-plots", "--out", out)[0] == 0
    assert json.loads((out / "summary.json").read_text())["files"] == first["files"]
    assert cli(capsys, "run", failing, "--plant", "simplified", "--no-plots", "--out", out)[0] == EXIT_BAD_INPUT
    # the earlier log and summary are gone with the failed rerun; the user's file stays
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "scenario.resolved.yaml"]
    assert "airspeed_mps: 49.0" in (out / "scenario.resolved.yaml").read_text()  # the failed rerun's own


def test_compare_says_why_a_plant_diverged(capsys, files):
    tmp, _, _ = files
    s = tmp / "stall.yaml"  # a steep slow climb: JSBSim stalls in the first second, the simplified plant does not
    s.write_text(SMALL.replace("slot_m: [2.5, 5.0]}", "slot_m: [2.5, 5.0], airspeed_mps: 16.0, gamma_rad: 0.7}"))
    code, err = cli(capsys, "compare", s, "--out", tmp / "cmp")
    assert code == EXIT_FAILED
    assert "formation compare: jsbsim diverged at t = " in err and "stall" in err
