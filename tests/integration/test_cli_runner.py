"""`formation run / compare / analyze` as a user types them: exit codes, one-line errors, no traceback."""

import subprocess
import sys

import pytest


def formation(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "testbed.cli.main", *args], capture_output=True, text=True, timeout=600, cwd=cwd
    )


def write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


BASE = """
name: t
duration_s: 2.0
followers:
  - {position_m: [-8.0, -8.0], slot_m: [2.5, -5.0]}
  - {position_m: [-10.0, 4.0], slot_m: [2.5, 5.0]}
"""

BAD = {
    "unknown key": (BASE + "colour: red\n", "colour"),
    "wrong type": (BASE.replace("duration_s: 2.0", "duration_s: long"), "duration_s"),
    "out of range": (BASE.replace("duration_s: 2.0", "duration_s: -1.0"), "duration_s"),
    "rates": (BASE + "rates: {control_hz: 100.0, fdm_hz: 250.0}\n", "fdm_hz"),
    "assumption 2": (BASE.replace("[2.5, 5.0]", "[-25.0, 5.0]") + "assignment: ray_scan_published\n", "Assumption 2"),
    "graph": (BASE + "graph: {pinned: [1], edges: []}\n", "graph"),
    "nested unknown": (BASE + "controller: {position: {k99: 1.0}}\n", "k99"),
}


# Each case is a `formation` process (most of it imports): one stays in the fast lane.
FAST_CASE = "unknown key"


@pytest.mark.parametrize(
    "case", [pytest.param(c, marks=() if c == FAST_CASE else pytest.mark.slow) for c in sorted(BAD)]
)
def test_bad_scenarios_exit_2_with_one_line(tmp_path, case):
    text, field = BAD[case]
    r = formation("run", str(write(tmp_path, text)), "--plant", "simplified", "--out", str(tmp_path / "o"))
    assert r.returncode == 2, (case, r.stderr)
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "s.yaml" in lines[0], lines


@pytest.mark.slow
def test_missing_file_and_bad_log(tmp_path):
    r = formation("run", str(tmp_path / "nope.yaml"))
    assert r.returncode == 2 and "nope.yaml" in r.stderr and "Traceback" not in r.stderr
    bad = write(tmp_path, "a,b\n1,2\n", "log.csv")
    r = formation("analyze", str(bad))
    assert r.returncode == 2 and "missing columns" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("value", ["0", "two", "65"])
def test_bad_workers_exit_2_with_one_line(tmp_path, value):
    r = formation("run", "scenarios/paper_diamond.yaml", "--workers", value, "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "workers" in lines[0] and repr(value) in lines[0] and "1 .. 64" in lines[0], lines


@pytest.mark.slow
def test_run_then_analyze(tmp_path):
    out = tmp_path / "run"
    r = formation("run", "scenarios/paper_diamond.yaml", "--plant", "simplified", "--duration", "3", "--out", str(out))
    assert r.returncode == 0, r.stderr
    for f in ("log.csv", "summary.json", "scenario.resolved.yaml", "plots/trajectories.png", "plots/inputs.png"):
        assert (out / f).is_file(), f
    r = formation("analyze", str(out / "log.csv"), "--no-plots")
    assert r.returncode == 0 and "min_separation_m" in r.stdout
