"""The pre-flight check (`testbed.plan.preflight`, `formation check`): nothing is flown."""

import dataclasses
import math
import subprocess
from pathlib import Path

import pytest

from testbed.plan.flight_plan import plan_flight
from testbed.plan.preflight import Finding, _who, is_feasible, verdict
from testbed.scenario.loading import load_scenario
from testbed.scenario.spec import Scenario
from testbed.studies.formation_generator import generate_formation
from testbed.studies.formation_set import formation_set

ROOT = Path(__file__).resolve().parents[4]
FORMATION = ROOT / ".venv" / "bin" / "formation"

# Three followers in one row behind each other, slots in a row ahead (offset by a few dm so that
# Assumption 3 holds): Algorithm 1 sends the front start to the rear slot, the paths overlap.
# A nearly collinear lane under the paper's Algorithm 1 as published and free timing.
LANE = """
name: lane
assignment: ray_scan_published
controller: {path_timing: {mode: free}}
followers:
  - {position_m: [-10.0, 0.0], slot_m: [-4.0, 0.2]}
  - {position_m: [-14.0, 0.3], slot_m: [-8.0, -0.2]}
  - {position_m: [-18.0, -0.3], slot_m: [-12.0, 0.0]}
"""

# A leader descending at 2 m/s (gamma = -0.067 rad): gravity cancels most of the drag.
DESCENDING = """
name: descending
leader: {velocity_mps: [30.0, -2.0], sine_amplitude_mps: [0.0, 0.0], sine_omega_rad_s: 0.0}
followers:
  - {position_m: [-10.0, -6.0], slot_m: [0.0, -3.0], gamma_rad: -0.0666, airspeed_mps: 30.0666}
  - {position_m: [-12.0, 5.0], slot_m: [0.0, 3.0], gamma_rad: -0.0666, airspeed_mps: 30.0666}
"""


def check_scenario(scenario) -> list[Finding]:
    """The findings of a scenario file or a loaded scenario, as ``formation check`` prints them."""
    loaded = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    return list(plan_flight(loaded).findings)


def scenario(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return load_scenario(p)


def risky(findings: list[Finding], code: str) -> list[Finding]:
    return [f for f in findings if f.level == "risky" and f.code == code]


@pytest.mark.parametrize("name", ["paper_diamond", "v_six", "climbing_line"])
def test_shipped_scenarios_are_feasible(name):
    findings = check_scenario(ROOT / "scenarios" / f"{name}.yaml")
    assert is_feasible(findings), [f.line() for f in findings if f.level == "risky"]
    assert {f.code for f in findings} == {  # "transit" appears only when risky
        "clearance",
        "collinear",
        "braking",
        "acceleration",
        "envelope",
        "observer",
        "start",
    }
    assert verdict(findings).startswith("verdict: feasible")


def test_paper_clearance_is_reported_with_its_numbers():
    (f,) = [f for f in check_scenario(ROOT / "scenarios" / "paper_diamond.yaml") if f.code == "clearance"]
    assert f.level == "ok" and "followers 2 and 3" in f.message and "1.29 m" in f.message


def test_lane_formation_names_the_overlapping_pairs(tmp_path):
    findings = check_scenario(scenario(tmp_path, LANE))
    collinear = risky(findings, "collinear")
    assert {tuple(int(w) for w in f.message.split(":")[0].split() if w.isdigit()) for f in collinear} == {
        (1, 2),
        (1, 3),
        (2, 3),
    }
    assert risky(findings, "clearance") and not is_feasible(findings)
    assert all("remedy" in f.message for f in collinear)
    assert verdict(findings).startswith("verdict: risky")


def test_the_same_lane_with_the_defaults_flies_synchronised(tmp_path):
    text = LANE.replace("assignment: ray_scan_published\ncontroller: {path_timing: {mode: free}}\n", "")
    findings = check_scenario(scenario(tmp_path, text))
    assert is_feasible(findings), [f.line() for f in findings if f.level == "risky"]
    assert any(f.code == "collinear" and "flown synchronised" in f.message for f in findings)
    assert any(f.code == "timing" for f in findings)


def test_descending_leader_is_risky_for_braking(tmp_path):
    # derived_bounds: false keeps the fixed 3 m/s cap, which the check must flag (with the default the cap is derived)
    findings = check_scenario(scenario(tmp_path, DESCENDING + "controller: {derived_bounds: false}\n"))
    (braking,) = risky(findings, "braking")
    assert "followers 1, 2" in braking.message and "max_relative_speed <=" in braking.message
    # the remedy it computes is itself feasible
    cap = float(braking.message.split("max_relative_speed <= ")[1].split()[0])
    fixed = DESCENDING + f"controller: {{derived_bounds: false, position: {{max_relative_speed: {cap}}}}}\n"
    assert not risky(check_scenario(scenario(tmp_path, fixed, "fixed.yaml")), "braking")
    assert not risky(findings, "acceleration") and not risky(findings, "clearance")


def test_slow_envelope_against_long_transit_is_risky(tmp_path):
    text = DESCENDING.replace("velocity_mps: [30.0, -2.0]", "velocity_mps: [30.0, 0.0]")
    text += "controller: {derived_bounds: false, performance: {kappa: 0.5}}\n"  # 3 / kappa = 6 s
    (f,) = risky(check_scenario(scenario(tmp_path, text)), "envelope")
    # Closed form of the transit (defaults k11 = 0.3 1/s, cap 3 m/s, threshold 0.5 m): at the cap down to
    # d* = cap / k11 = 10 m, then exp(-k11 t) from d* to the threshold.
    length = float(f.message.split(" m, at the relative-speed cap")[0].split(", ")[-1])
    starts, slots = [(-20.0, -6.0), (-22.0, 5.0)], [(0.0, -3.0), (0.0, 3.0)]  # leader-fixed: leader at [10, 0]
    (length,) = [d for d in (math.dist(p, q) for p in starts for q in slots) if f"{d:.3g}" == f"{length:.3g}"]
    k, cap, threshold = 0.3, 3.0, 0.5
    transit = (length - cap / k) / cap + math.log(cap / k / threshold) / k
    assert f"transit ~{transit:.3g} s" in f.message
    assert f"kappa <= {math.floor(100 * 3.0 / transit) / 100:g} 1/s" in f.message


def test_a_flight_shorter_than_its_transit_is_risky_and_the_remedy_clears_it(tmp_path):
    (f,) = risky(check_scenario(scenario(tmp_path, DESCENDING + "duration_s: 15.0\n")), "transit")
    transit = float(f.message.split("transit ~")[1].split()[0])
    assert transit > 15.0 and "followers 1, 2" in f.message
    remedy = float(f.message.split("duration_s >= ")[1].split()[0])
    assert remedy == math.ceil(1.2 * transit) or abs(remedy - 1.2 * transit) < 0.01 * transit  # 3 digits printed
    fixed = DESCENDING + f"duration_s: {remedy}\n"
    assert not risky(check_scenario(scenario(tmp_path, fixed, "fixed.yaml")), "transit")


def test_a_synchronised_grid_with_many_lane_pairs_is_feasible():
    # 12 followers: more lane pairs than MAX_PAIR_LINES, and the overflow line is no more risky than the rest
    (grid,) = [s for s in formation_set() if s.name == "grid_three_by_four"]
    findings = check_scenario(grid)
    assert is_feasible(findings), [f.line() for f in findings if f.level == "risky"]
    assert any(f.code == "clearance" and f.message.startswith("and ") for f in findings)


def test_observer_error_against_the_envelope_floor(tmp_path):
    # A 1 m/s sine at 0.5 rad/s (a_bar = 0.5 m/s^2 > the observer's sign gain 0.1): with the fixed floor
    # varpi_inf = 0.05 the lag cannot fit; the remedy the check computes clears the finding.
    text = DESCENDING.replace(
        "velocity_mps: [30.0, -2.0], sine_amplitude_mps: [0.0, 0.0], sine_omega_rad_s: 0.0",
        "velocity_mps: [30.0, 0.0], sine_amplitude_mps: [0.0, 1.0], sine_omega_rad_s: 0.5",
    ).replace("gamma_rad: -0.0666, airspeed_mps: 30.0666", "gamma_rad: 0.0, airspeed_mps: 30.0")
    (f,) = risky(check_scenario(scenario(tmp_path, text + "controller: {derived_bounds: false}\n")), "observer")
    assert "does not dominate a_bar = 0.5 m/s^2" in f.message and "graph depth 2" in f.message
    floor = float(f.message.split("varpi_inf >= ")[-1])
    fixed = text + f"controller: {{derived_bounds: false, performance: {{varpi_inf: {floor}}}}}\n"
    assert not risky(check_scenario(scenario(tmp_path, fixed, "fixed.yaml")), "observer")
    # the derived default applies the same rule
    assert not risky(check_scenario(scenario(tmp_path, text, "derived.yaml")), "observer")


def test_generated_formation_is_feasible_and_findings_are_one_line():
    findings = check_scenario(generate_formation(8, seed=0))
    assert is_feasible(findings)
    assert all("\n" not in f.line() and f.as_dict()["level"] in ("ok", "risky") for f in findings)


@pytest.mark.parametrize(
    ("indices", "expected"),
    [
        ([], ""),
        ([4], "5"),
        ([0, 1], "1, 2"),  # a pair stays a list
        ([0, 1, 2], "1-3"),
        ([0, 1, 2, 4, 6, 7, 8], "1-3, 5, 7-9"),
        ([0, 2, 4], "1, 3, 5"),
        ([8, 0, 7, 2, 1, 6, 4], "1-3, 5, 7-9"),  # any order, as sorted
        ([3, 3, 4, 5], "4-6"),  # a repeat counts once
        (list(range(256)), "1-256"),
        ([0, 1, 3, 4, 5, 9, 10], "1, 2, 4-6, 10, 11"),
    ],
)
def test_follower_lists_read_as_ranges(indices, expected):
    assert _who(indices) == expected


def test_a_short_flight_of_a_large_formation_names_its_followers_as_one_range():
    # 16 generated followers flown 1 s: every one is still on its way at the end (transit > 1 s)
    sc = dataclasses.replace(generate_formation(16, seed=0), duration_s=1.0)
    (f,) = risky(check_scenario(sc), "transit")
    assert f.message.startswith("followers 1-16: "), f.message


def test_cli_check_exit_codes(tmp_path):
    def check(path):
        return subprocess.run(
            [str(FORMATION), "check", str(path)], capture_output=True, text=True, timeout=120, cwd=ROOT
        )

    lane = tmp_path / "lane.yaml"
    lane.write_text(LANE)
    bad = tmp_path / "bad.yaml"
    bad.write_text(LANE + "colour: red\n")
    r = check(ROOT / "scenarios" / "paper_diamond.yaml")
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip().splitlines()[-1].startswith("verdict: feasible")
    r = check(lane)
    assert r.returncode == 1 and "risky collinear: followers 1 and 2" in r.stdout
    r = check(bad)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "colour" in lines[0] and "bad.yaml" in lines[0], lines
