"""The replays of a flight: ``formation run --acmi`` writes what ``formation export`` writes of its
log, and the animation's artists at t = 15 s hold the log's positions (a 20 s simplified flight of
paper_diamond, flown once for the module)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from testbed.cli.main import main
from testbed.files.log_csv import read_csv_log
from testbed.flight.run import run_scenario
from testbed.replay.acmi import ACMI_FILE
from testbed.replay.animation import build_animation
from testbed.replay.meta import replay_meta

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper_diamond.yaml"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("paper_diamond")
    result = run_scenario(str(PAPER), plant="simplified", duration_s=20.0, out_dir=out, acmi=True)
    assert result.success, result.message
    return out


def test_run_acmi_is_the_export_of_its_log(run_dir, tmp_path, capsys):
    assert ACMI_FILE in (run_dir / "summary.json").read_text()  # listed: a rerun removes it
    assert main(["export", str(run_dir / "log.csv"), "--out", str(tmp_path / "e.acmi")]) == 0
    assert "1001 frames, 4 followers" in capsys.readouterr().out
    assert (tmp_path / "e.acmi").read_bytes() == (run_dir / ACMI_FILE).read_bytes()


@pytest.mark.parametrize("frame", ["leader", "inertial"])
def test_the_animation_at_15_s_holds_the_logged_positions(run_dir, frame):
    log = read_csv_log(run_dir / "log.csv")
    anim = build_animation(log, replay_meta(run_dir / "log.csv"), frame=frame, speed=10.0)
    anim.show(anim.tick_at(15.0))
    rows = log[np.isclose(log["t"], 15.0, rtol=0, atol=1e-9)].sort_values("uav")
    assert len(rows) == 4 and anim.clock.get_text().startswith("t =  15.00 s")
    x, z = rows["x"].to_numpy(), rows["z"].to_numpy()
    if frame == "leader":
        x, z = x - rows["leader_x"].to_numpy(), z - rows["leader_z"].to_numpy()
    np.testing.assert_allclose(anim.followers.get_offsets(), np.column_stack([x, z]), rtol=0, atol=1e-9)
    if frame == "inertial":  # the view follows the leader
        x0, x1 = anim.fig.axes[0].get_xlim()
        assert x0 < rows["leader_x"].iloc[0] < x1
