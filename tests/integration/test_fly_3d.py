"""A turning 3-D flight end to end on both plants: `formation run` of the orbit scenario with plots and the Tacview
replay, judged by the issue's acceptance (testbed/studies/acceptance_3d.py: no collision, within 1 m by 40 s, the
orbit's slot error after 40 s at most 0.5 m, inputs and bank inside their limits).  The orbit is one of the six
scenarios of docs/three-d-results.md; the bounds are the issue's, not this flight's figures."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from testbed.cli.main import main
from testbed.studies.acceptance_3d import judge_3d

ROOT = Path(__file__).resolve().parents[2]
ORBIT = ROOT / "scenarios" / "3d" / "orbit.yaml"


@pytest.mark.parametrize("plant", ["simplified", pytest.param("jsbsim", marks=pytest.mark.slow)])
def test_the_orbit_flies_and_passes(plant: str, tmp_path: Path) -> None:
    out = tmp_path / plant
    code = main(["run", str(ORBIT), "--plant", plant, "--duration", "60", "--out", str(out), "--acmi"])
    assert code == 0
    log = pd.read_csv(out / "log.csv")
    summary = json.loads((out / "summary.json").read_text())
    verdict = judge_3d(log, summary, thrust_limits=(0.0, 120.0), elevator_max_rad=0.8, bank_max_rad=math.radians(35.0))
    assert verdict["broken"] == [], verdict
    assert verdict["turn_samples"] > 0  # the orbit is judged after 40 s: it turns from 10 s to 73 s
    # the figures and the replay of a 3-D flight
    for name in ("top_view.png", "lateral_3d.png", "trajectories.png"):
        assert (out / "plots" / name).stat().st_size > 0
    # the replay carries bank and heading (T=lon|lat|alt|roll|pitch|yaw): in the left orbit the followers bank left
    # (Tacview's roll < 0) by about the leader's 17 deg, and their heading turns through the whole circle
    poses = [
        [float(v) for v in line.split("T=")[1].split(",")[0].split("|")]
        for line in (out / "flight.txt.acmi").read_text().splitlines()
        if line.startswith("100") and "T=" in line and line.split("T=")[1].count("|") >= 5
    ]
    rolls, yaws = [p[3] for p in poses], [p[5] for p in poses]
    assert min(rolls) < -10.0
    assert max(yaws) - min(yaws) > 300.0
    # the summary's 3-D figures: every follower converged, per-segment errors
    three_d = summary["three_d"]["per_follower"]
    assert len(three_d) == 4 and all(f["converged_from_s"] is not None for f in three_d)
