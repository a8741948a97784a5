"""The figures of a 3-D log (testbed.analysis.plots: top_view.png, lateral_3d.png, separation.png in 3-D), drawn
from the synthetic 3-D flight of tests/unit/testbed/three_d_log.py, read back from the figures' artists; and a
2-D log never reaching the 3-D code."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from testbed.analysis import plots
from testbed.analysis.log3d import LATERAL_LIMITS, is_3d
from testbed.analysis.plots import CONDITION_FIGURES, FIGURES, THREE_D_FIGURES, leader_frame, make_plots
from tests.unit.testbed.analysis.test_plots import PNG_MAGIC, _full_log
from tests.unit.testbed.three_d_log import SLOTS_M, synthetic_3d_log

ROOT = Path(__file__).resolve().parents[4]


LIMITS = {"simplified": {}, "jsbsim": {"bank_max_rad": 0.5}}


@pytest.fixture(scope="module")
def drawn(tmp_path_factory) -> dict:
    """{plant: (log, paths, {file name: figure})}: make_plots of the synthetic 3-D log (20 s at 0.5 s) of each
    plant once, its figures kept as well as saved (the jsbsim one with a bank limit of 0.5 rad given)."""
    out = {}
    save = plots._save
    for plant in ("simplified", "jsbsim"):
        kept: dict = {}

        def keep(fig, path, kept=kept):
            kept[Path(path).name] = fig
            return save(fig, path)

        log = synthetic_3d_log(plant=plant, duration=20.0, dt=0.5)
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(plots, "_save", keep)
            paths = make_plots(log, tmp_path_factory.mktemp(plant), title="3-D", limits=LIMITS[plant])
        out[plant] = (log, paths, kept)
    return out


@pytest.mark.parametrize("plant", ["simplified", "jsbsim"])
def test_a_3d_log_gets_the_3d_figures_last(plant, drawn):
    _, paths, figures = drawn[plant]
    assert [p.name for p in paths] == list(FIGURES) + list(THREE_D_FIGURES)
    for p in paths:
        assert p.read_bytes()[:8] == PNG_MAGIC
    texts = [t.get_text() for ax in figures["lateral_3d.png"].axes for t in ax.texts]
    assert any("aileron_rad: NaN throughout" in t for t in texts) == (plant == "simplified")


def test_a_2d_log_never_reaches_the_3d_code(tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise AssertionError("3-D code on a 2-D log")

    for name in ("_top_view", "_lateral_3d", "separation_3d"):
        monkeypatch.setattr(plots, name, boom)
    log = _full_log()
    assert not is_3d(log) and not is_3d(log.assign(y=0.0))  # y alone is not 3-D: chi is needed too
    names = [p.name for p in make_plots(log.assign(wind_x=1.0, wind_z=0.0), tmp_path)]
    assert names == [*FIGURES, CONDITION_FIGURES[0]]


def test_leader_frame_turns_by_the_course():
    """R(chi)^T: a point 10 m along +y is 10 m ahead of a leader on course +90 deg, and 10 m to the right (-10 m
    left) of one on course 180 deg; a point ahead at course chi is (d cos chi, d sin chi) inertially."""
    ahead, left = leader_frame(np.array([0.0, 0.0]), np.array([10.0, 10.0]), np.array([math.pi / 2, math.pi]))
    np.testing.assert_allclose(ahead, [10.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(left, [0.0, -10.0], atol=1e-12)
    chi = np.linspace(-7, 7, 15)
    ahead, left = leader_frame(5 * np.cos(chi), 5 * np.sin(chi), chi)
    np.testing.assert_allclose(ahead, 5.0, atol=1e-12)
    np.testing.assert_allclose(left, 0.0, atol=1e-12)


def test_top_view_draws_the_ground_tracks_and_the_slots_in_the_leaders_frame(drawn):
    log, _, figures = drawn["simplified"]
    fig = figures["top_view.png"]
    inertial, frame = fig.axes[:2]
    assert plots.TOP_VIEW_NOTE in inertial.get_title() and "LEFT" in plots.TOP_VIEW_NOTE
    assert inertial.get_xlabel() == "x [m]" and inertial.get_ylabel().startswith("y [m]")
    lines = {ln.get_label(): ln for ln in inertial.get_lines()}
    for u, part in log.groupby("uav"):
        part = part.sort_values("t")
        np.testing.assert_array_equal(lines[f"UAV {u}"].get_xdata(), part["x"])
        np.testing.assert_array_equal(lines[f"UAV {u}"].get_ydata(), part["y"])
    lead = log[log["uav"] == 1].sort_values("t")
    np.testing.assert_array_equal(lines["virtual leader"].get_ydata(), lead["leader_y"])
    # the leader's frame: the tracks end at slot + R(chi_L)^T e, within |e(20 s)| = |e0| exp(-5) of the slot
    flines = {ln.get_label(): ln for ln in frame.get_lines()}
    for u, part in log.groupby("uav"):
        line = flines[f"UAV {u}"]
        end = np.array([line.get_xdata()[-1], line.get_ydata()[-1]])
        e_end = float(part.sort_values("t")["e_slot"].iloc[-1])
        assert np.linalg.norm(end - SLOTS_M[u - 1, :2]) <= e_end + 1e-9, (u, end)
    # the slot stars of the leader's frame are (slot_x, slot_y)
    stars = frame.collections[-1].get_offsets()
    np.testing.assert_allclose(stars, SLOTS_M[:, :2], atol=0)
    # the true slots p - e, seen in the leader's frame, are the logged slots (to rounding)
    for _, part in log.groupby("uav"):
        ahead, left = leader_frame(
            (part["x"] - part["e_x"] - part["leader_x"]).to_numpy(),
            (part["y"] - part["e_y"] - part["leader_y"]).to_numpy(),
            part["leader_chi"].to_numpy(),
        )
        np.testing.assert_allclose(ahead, part["slot_x"], atol=1e-9)
        np.testing.assert_allclose(left, part["slot_y"], atol=1e-9)


def levels(ax) -> list[float]:
    """The dotted horizontal lines of a panel: its limits."""
    return sorted({round(float(ln.get_ydata()[0]), 12) for ln in ax.get_lines() if ln.get_linestyle() == ":"})


def test_lateral_3d_draws_the_limits(drawn, tmp_path):
    bank = drawn["simplified"][2]["lateral_3d.png"].axes[0]
    assert levels(bank) == [-round(math.radians(35.0), 12), round(math.radians(35.0), 12)]  # the default
    log, _, figures = drawn["jsbsim"]
    bank, aileron, cross, slot = figures["lateral_3d.png"].axes[:4]
    assert levels(bank) == [-0.5, 0.5]  # the limit given
    assert levels(aileron) == [-0.5, 0.5]  # the default
    lines = {ln.get_label(): ln for ln in cross.get_lines()}
    part = log[log["uav"] == 2].sort_values("t")
    np.testing.assert_array_equal(lines["UAV 2"].get_ydata(), part["e_cross"])
    np.testing.assert_array_equal({ln.get_label(): ln for ln in slot.get_lines()}["UAV 2"].get_ydata(), part["e_slot"])
    with pytest.raises(TypeError, match="allowed: thrust_min_n, thrust_max_n, elevator_max_rad, bank_max_rad"):
        make_plots(log, tmp_path, limits={"roll_max": 1.0})


def test_the_lateral_limits_are_the_plants():
    from fdm_bridge.simplified_3d import DEFAULT_BANK_LIMIT_RAD

    assert LATERAL_LIMITS["bank_max_rad"] == DEFAULT_BANK_LIMIT_RAD
    tree = ET.parse(ROOT / "aircraft" / "aerosonde" / "aerosonde.xml")
    (summer,) = [e for e in tree.iter("summer") if e.get("name") == "fcs/aileron-cmd-rad"]
    clip = summer.find("clipto")
    assert (float(clip.findtext("min")), float(clip.findtext("max"))) == (
        -LATERAL_LIMITS["aileron_max_rad"],
        LATERAL_LIMITS["aileron_max_rad"],
    )
    bank = [e for e in tree.iter("property") if (e.text or "").strip() == "fcs/bank-limit-rad"]
    assert abs(float(bank[0].get("value")) - LATERAL_LIMITS["bank_max_rad"]) < 5e-5  # 0.6109: 4 decimals of 35 deg


def test_separation_is_3d_in_a_3d_log(drawn):
    """Followers 1 and 2 sit in slots 20 m apart in y (10 m left, 10 m right) and 0 apart in x and z: the x-z
    distance would be their errors' only; the figure draws the 3-D one."""
    log, _, figures = drawn["simplified"]
    ax = figures["separation.png"].axes[0]
    assert "3-D distance" in ax.get_title()
    a = log[log["uav"] == 1].sort_values("t")
    b = log[log["uav"] == 2].sort_values("t")
    d = np.sqrt(
        (a["x"].to_numpy() - b["x"].to_numpy()) ** 2
        + (a["y"].to_numpy() - b["y"].to_numpy()) ** 2
        + (a["z"].to_numpy() - b["z"].to_numpy()) ** 2
    )
    np.testing.assert_allclose({ln.get_label(): ln for ln in ax.get_lines()}["1-2"].get_ydata(), d, rtol=1e-15)
    assert d.min() > 20.0 - 5.1 - 3.8  # the slots' 20 m less both initial errors' sizes


def test_a_sparse_3d_log_of_twelve_followers_draws_without_a_warning(tmp_path):
    """Beyond 10 followers (no legend per follower, the 40 closest pairs), a follower without rows for 1.5 s and
    one NaN row: every figure, the recording and both films are drawn, and nothing warns (a NaN reaching an
    axis limit or a mean of nothing would)."""
    import warnings

    from testbed.replay.acmi import acmi_text
    from testbed.replay.animation import build_animation
    from testbed.replay.meta import ReplayMeta

    log = synthetic_3d_log(n=12, duration=6.0, dt=0.5)
    log = log.drop(index=log[(log["uav"] == 3) & (log["t"] > 2) & (log["t"] < 4)].index)
    log.loc[(log["uav"] == 5) & (log["t"] == 3.0), ["x", "y", "z", "chi", "phi"]] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert [p.name for p in make_plots(log, tmp_path)] == [*FIGURES, *THREE_D_FIGURES]
        text = acmi_text(log, ReplayMeta())
        for frame in ("leader", "inertial"):
            build_animation(log, ReplayMeta(), frame=frame, still=True).show(6)
    # at t = 3 s followers 3 (no row) and 5 (a NaN row) have no line; the other ten have one each
    frame = text.split("\n#3\n", 1)[1].split("\n#", 1)[0].splitlines()
    ids = [line.split(",", 1)[0] for line in frame]
    assert [i for i in ids if 0x1000 < int(i, 16) < 0x2000] == [
        f"{0x1000 + u:X}" for u in range(1, 13) if u not in (3, 5)
    ]
