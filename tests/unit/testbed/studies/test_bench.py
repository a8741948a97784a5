"""The bench's own flights print no pre-flight findings (``formation bench``), and its 3-D goal is judged and printed
from given figures; nothing is timed here."""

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


def _three_d_side(loop, plant):
    return {"loop": loop, "plant": plant, "bridge": 0.0, "controller": loop - plant, "logging": 0.0, "other": 0.0}


def test_the_three_d_goal_is_judged_on_the_twin_pair_on_each_plant_and_printed():
    from testbed.studies.bench import evaluate_goals, format_three_d

    def pair(label, name, ratios):
        plants = {}
        for plant, ratio in ratios.items():
            fused = plant == "simplified"
            two, three = _three_d_side(2.0, 0.0 if fused else 1.0), _three_d_side(2.0 * ratio, 0.0 if fused else 1.0)
            plants[plant] = {
                "us_per_follower_tick_2d": two,
                "us_per_follower_tick_3d": three,
                "ratio": ratio,
                "round_ratios": [ratio],
                "phase_ratios": {k: (three[k] / two[k] if two[k] > 0 else None) for k in two},
                "fused_2d": fused,
                "fused_3d": fused,
                "ticks": 201,
                "flew": True,
            }
        return {"pair": label, "scenario_2d": "paper_diamond", "scenario_3d": name, "plants": plants}

    three_d = {
        "duration_s": 2.0,
        "repetitions": 1,
        "pairs": [
            pair("diamond, y = 0 twin", "diamond_in_3d", {"simplified": 1.4, "jsbsim": 1.2}),
            pair("turning", "orbit", {"simplified": 1.0, "jsbsim": 2.0}),  # not judged: another formation
        ],
    }
    goals = evaluate_goals({"three_d": three_d})
    assert goals["three_d_ratio_simplified"]["value"] == 1.4 and goals["three_d_ratio_simplified"]["met"] is False
    assert goals["three_d_ratio_jsbsim"]["value"] == 1.2 and goals["three_d_ratio_jsbsim"]["met"] is True
    assert evaluate_goals({})["three_d_ratio_jsbsim"]["met"] is None  # not measured
    text = "\n".join(format_three_d(three_d))
    assert "| diamond, y = 0 twin | simplified | 3-D diamond_in_3d | 2.8 | (in controller) |" in text
    assert "| diamond, y = 0 twin | jsbsim | 2-D paper_diamond | 2 | 1 | 0 | 1 | 0 | 0 |  |" in text
    assert "| turning | jsbsim | 3-D orbit | 4 |" in text and text.count("3-D / 2-D of the medians") == 4
