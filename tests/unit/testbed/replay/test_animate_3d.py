"""The animation's top view of a 3-D log (testbed/replay/animation.py) on the synthetic 3-D flight of
tests/unit/testbed/three_d_log.py: what its artists hold at a tick is the log's, in the leader's turning frame and
over the ground; separations in 3-D; a 2-D log never reaching the 3-D code."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from controller.errors import ConfigError
from testbed.analysis.plots import leader_frame
from testbed.replay import animation
from testbed.replay.animation import build_animation, save_animation
from testbed.replay.meta import ReplayMeta
from tests.unit.testbed.analysis.test_plots import _full_log
from tests.unit.testbed.three_d_log import SLOTS_M, synthetic_3d_log


@pytest.fixture(scope="module")
def log3d():
    return synthetic_3d_log(duration=30.0, dt=0.1)


def rows_at(log, k: int):
    t = np.sort(log["t"].unique())[k]
    return log[log["t"] == t].sort_values("uav")


@pytest.mark.parametrize("tick", [0, 100, 300])
def test_leader_frame_holds_the_turning_frame(log3d, tick):
    anim = build_animation(log3d, ReplayMeta(), frame="leader", still=True)
    anim.show(tick)
    r = rows_at(log3d, tick)
    ahead, left = leader_frame(
        (r["x"] - r["leader_x"]).to_numpy(), (r["y"] - r["leader_y"]).to_numpy(), r["leader_chi"].to_numpy()
    )
    np.testing.assert_allclose(anim.followers.get_offsets(), np.column_stack([ahead, left]), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(anim.slots.get_offsets(), SLOTS_M[:, :2])  # the slots stand still
    assert anim.leader.get_xdata()[0] == 0.0 and anim.leader.get_ydata()[0] == 0.0
    ax = anim.fig.axes[0]
    assert ax.get_xlabel() == "ahead of the leader [m]" and ax.get_ylabel() == "to the leader's left [m]"
    assert "top view" in anim.fig._suptitle.get_text()
    assert len(anim.regions.get_paths()) == 0  # Omega_ib lives in x-z: not drawn from above


def test_inertial_top_view_holds_the_ground_positions_and_the_turning_slots(log3d):
    anim = build_animation(log3d, ReplayMeta(), frame="inertial", still=True)
    ax = anim.fig.axes[0]
    for tick in (0, 75, 150, 225, 300):  # 0 to 206 deg of the circle
        anim.show(tick)
        r = rows_at(log3d, tick)
        np.testing.assert_array_equal(anim.followers.get_offsets(), r[["x", "y"]].to_numpy())
        np.testing.assert_allclose(
            anim.slots.get_offsets(), (r[["x", "y"]].to_numpy() - r[["e_x", "e_y"]].to_numpy()), rtol=0, atol=0
        )
        assert (anim.leader.get_xdata()[0], anim.leader.get_ydata()[0]) == tuple(r[["leader_x", "leader_y"]].iloc[0])
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        xy = anim.followers.get_offsets()
        assert np.all((xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1)), tick
        line = anim.trails[1]
        np.testing.assert_array_equal(line.get_ydata(), log3d[log3d["uav"] == 2].sort_values("t")["y"][: tick + 1])
    assert ax.get_ylabel() == "y [m] (to the left of x)"


def test_separations_are_3d(log3d):
    """Follower 2 put 0.3 m from follower 1 in x and y but 10 m above it: in the drawn plane they touch, in 3-D
    they are 10 m apart, so their segment is grey and the worst separation is not theirs."""
    log = log3d.copy()
    one, two = log["uav"] == 1, log["uav"] == 2
    for c in ("x", "y"):
        log.loc[two, c] = log.loc[one, c].to_numpy() + 0.3 / np.sqrt(2)
    log.loc[two, "z"] = log.loc[one, "z"].to_numpy() + 10.0
    anim = build_animation(log, ReplayMeta(collision_radius_m=1.0), frame="inertial", still=True)
    anim.show(200)
    segments = anim.links.get_segments()
    colors = anim.links.get_colors()
    k = next(i for i, s in enumerate(segments) if np.allclose(s[0], anim.followers.get_offsets()[0]) and np.allclose(
        s[1], anim.followers.get_offsets()[1]))  # fmt: skip
    assert tuple(colors[k]) == animation._GREY
    assert "UAV 1-2" not in anim.worst.get_text() and "worst separation so far" in anim.worst.get_text()


def test_a_2d_log_never_reaches_the_3d_code(monkeypatch):
    def boom(*args, **kwargs):
        raise AssertionError("3-D code on a 2-D log")

    for name in ("separation_3d", "leader_frame", "require_3d"):
        monkeypatch.setattr(animation, name, boom)
    for frame in ("leader", "inertial"):
        anim = build_animation(_full_log(), ReplayMeta(), frame=frame, still=True)
        assert anim._depth is None and anim._slot_track is None


def test_a_3d_log_without_its_columns_is_refused_in_one_line(log3d):
    with pytest.raises(ConfigError) as exc:
        build_animation(log3d.drop(columns=["leader_chi"]), ReplayMeta(), still=True, source="log = 'a.csv'")
    assert str(exc.value) == (
        "log = 'a.csv': a 3-D log (it has y, chi) lacks column(s) leader_chi; the 3-D animation needs y, chi, "
        "leader_y, leader_chi, slot_y, e_x, e_y (docs/log-format.md)"
    )


def test_a_3d_gif_has_its_frames(tmp_path):
    log = synthetic_3d_log(duration=10.0, dt=0.5)
    anim = build_animation(log, ReplayMeta(), frame="leader", speed=50.0)
    out, _, note = save_animation(anim, tmp_path / "a.gif", dpi=20)
    assert note == "" and anim.n_frames == 6  # floor(25 * 10 / 50) + 1
    with Image.open(out) as gif:
        assert gif.n_frames == 6
