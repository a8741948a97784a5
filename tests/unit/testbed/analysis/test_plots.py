"""Tests of testbed.analysis.plots: every figure is written as a real PNG, for full and sparse logs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from controller.errors import ConfigError
from testbed.analysis.plots import CONDITION_FIGURES, DEFAULT_LIMITS, FIGURES, make_plots

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

# Table 1 with the identity assignment, leader p_l(t) = (10 + 30 t, 0.5 (1 - cos 0.2 t)), i.e.
# p_l(0) = (10, 0) and p_l_dot = (30, 0.1 sin 0.2 t) (Section 4).
P0 = np.array([[-8.0, -8.0], [-10.0, 4.0], [-12.0, 3.0], [-9.0, 12.0]])
D_IL = np.array([[2.5, -5.0], [2.5, 5.0], [-2.5, 0.0], [-2.5, 10.0]])


def _full_log(n: int = 4, duration: float = 6.0, dt: float = 0.05) -> pd.DataFrame:
    """A complete log (every column of docs/log-format.md): each follower flies straight to its
    slot in the LFRF, e = b exp(-t), plus plausible made-up inner-loop signals."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    lead = np.column_stack([10 + 30 * t, 0.5 * (1 - np.cos(0.2 * t))])
    rng = np.random.default_rng(0)
    if n <= 4:
        p0, d = P0[:n], D_IL[:n]
    else:  # a column of followers behind a column of slots
        p0 = np.column_stack([np.full(n, -10.0), 3.0 * np.arange(n)])
        d = np.column_stack([np.full(n, 5.0), 3.0 * np.arange(n) + 0.5])
    parts = []
    for i in range(n):
        b = p0[i] - np.array([10.0, 0.0]) - d[i]
        e = b[None, :] * np.exp(-t)[:, None]
        pos = lead + d[i] + e
        bound = 0.5 * (0.45 * np.exp(-0.8 * t) + 0.05)
        cols = {
            "t": t,
            "uav": i + 1,
            "slot": i + 1,
            "x": pos[:, 0],
            "z": pos[:, 1],
            "V": 30 + e[:, 0] * -0.5,
            "gamma": 0.02 * np.exp(-t),
            "alpha": 0.03 + 0.01 * np.exp(-t),
            "q": -0.01 * np.exp(-t),
            "thrust_n": 12 + 90 * np.exp(-2 * t),
            "elevator_rad": -0.07 + 0.05 * np.exp(-t),
            "thrust_cmd_n": 12 + 100 * np.exp(-2 * t),
            "elevator_cmd_rad": -0.07 + 0.06 * np.exp(-t),
            "thrust_desired_n": 12 + 300 * np.exp(-2 * t),
            "elevator_desired_rad": -0.07 + 1.2 * np.exp(-t),
            "leader_x": lead[:, 0],
            "leader_z": lead[:, 1],
            "leader_x_est": lead[:, 0],
            "leader_z_est": lead[:, 1],
            "leader_vx_est": np.full_like(t, 30.0),
            "leader_vz_est": 0.1 * np.sin(0.2 * t),
            "x_des": lead[:, 0] + d[i, 0],
            "z_des": lead[:, 1] + d[i, 1],
            "e_x": e[:, 0],
            "e_z": e[:, 1],
            "slot_x": d[i, 0],
            "slot_z": d[i, 1],
            "b_x": b[0],
            "b_z": b[1],
            "c": 0.5,
            "e_V": -0.5 * np.exp(-t),
            "e_gamma": 0.01 * np.exp(-t),
            "e_alpha": 0.0,
            "e_q": 0.0,
            "e_T": 0.0,
            "e_delta": 0.0,
            "l": 0.1 * bound * np.sin(3 * t + i),
            "l_bound": bound,
        }
        for k in range(1, 11):
            cols[f"chi_hat_{k}"] = 0.1 * k * (1 - np.exp(-t)) + 0.01 * rng.normal(size=t.size)
        parts.append(pd.DataFrame(cols))
    return pd.concat(parts, ignore_index=True)


def _with_conditions(log: pd.DataFrame, wind: bool = True, measured: bool = True, links: bool = True):
    """``log`` with made-up columns of a flight under real conditions (docs/log-format.md): the wind at each
    follower, the measurements (truth + noise + a bias) and what the links delivered."""
    rng = np.random.default_rng(1)
    t, uav = log["t"].to_numpy(), log["uav"].to_numpy()
    out = log.copy()
    if wind:
        out["wind_x"] = -5.0 + 0.8 * np.sin(0.7 * t + uav)
        out["wind_z"] = 0.5 * np.cos(1.3 * t - uav)
    if measured:
        for c, sigma in (("x", 0.02), ("z", 0.03), ("V", 0.05), ("gamma", 0.002)):
            if c in out.columns:
                out[f"meas_{c}"] = out[c] + sigma * rng.normal(size=len(out)) + 0.5 * sigma
    if links:
        age = np.where(t < 0.2, np.nan, 0.05 + 0.05 * (rng.uniform(size=len(out)) < 0.2))
        out["link_age_max_s"] = age
        out["link_delivered"] = rng.integers(0, 3, size=len(out)).astype(float)
        out["link_waiting"] = np.where(t < 0.2, 2.0, 0.0)
        out["link_leader_age_s"] = age
    return out


def _check_pngs(paths, out_dir: Path, names: tuple[str, ...] = FIGURES):
    assert [p.name for p in paths] == list(names)
    for p in paths:
        assert p.parent == out_dir
        data = p.read_bytes()
        assert len(data) > 5_000, (p.name, len(data))  # a drawn figure, not an empty canvas
        assert data[:8] == PNG_MAGIC


# Drawing the six figures takes seconds: the fast lane draws them once, for the sparse log.
@pytest.mark.slow
def test_four_followers_full_log(tmp_path):
    out = tmp_path / "plots" / "run1"  # created, parents too
    paths = make_plots(
        _full_log(), out, title="table1 simplified", collision_radius_m=1.0, limits={"thrust_max_n": 120.0}
    )
    _check_pngs(paths, out)


@pytest.mark.slow
def test_one_follower_minimal_log(tmp_path):
    """Only the metric columns and one follower: the missing panels are replaced by notes."""
    keep = ["t", "uav", "x", "z", "e_x", "e_z", "b_x", "b_z", "c", "l", "l_bound", "thrust_cmd_n", "elevator_cmd_rad"]
    log = _full_log()
    log = log.loc[log.uav == 3, keep]
    _check_pngs(make_plots(log, tmp_path), tmp_path)


def test_many_followers_sparse_log(tmp_path):
    """12 followers and only t, uav, x, z, l, l_bound: lateral errors normalised in one panel, the
    40 closest of 66 pairs on separation.png, notes where columns are missing."""
    log = _full_log(n=12, duration=2.0, dt=0.1)[["t", "uav", "x", "z", "l", "l_bound"]]
    _check_pngs(make_plots(log, tmp_path), tmp_path)


def test_bad_arguments(tmp_path):
    log = _full_log(n=1, duration=1.0)
    with pytest.raises(TypeError, match="elevator_min_rad"):
        make_plots(log, tmp_path, limits={"elevator_min_rad": -0.8})
    with pytest.raises(ConfigError, match="x"):
        make_plots(log.drop(columns=["x"]), tmp_path)
    with pytest.raises(ConfigError, match="empty"):
        make_plots(log.iloc[:0], tmp_path)
    assert DEFAULT_LIMITS == {"thrust_min_n": 0.0, "thrust_max_n": 120.0, "elevator_max_rad": 0.8}


def test_conditions_figures(tmp_path):
    """A log with the wind, measured and link columns gets wind.png, measured.png and links.png after the six
    (three followers and few columns: the fast lane draws these once)."""
    log = _full_log(n=3, duration=2.0, dt=0.1)[["t", "uav", "x", "z", "V", "gamma"]]
    log = _with_conditions(log)
    _check_pngs(make_plots(log, tmp_path, title="gust jsbsim"), tmp_path, FIGURES + CONDITION_FIGURES)
    assert CONDITION_FIGURES == ("wind.png", "measured.png", "links.png")


@pytest.mark.slow
def test_conditions_figures_each_on_its_own(tmp_path):
    """Each conditions figure comes with its own columns only; measured.png draws the channels the log has
    (here x and z), and a log without any of the columns gets the six figures and nothing else."""
    base = _full_log(n=2, duration=2.0, dt=0.1)[["t", "uav", "x", "z"]]
    for wind, measured, links, names in (
        (True, False, False, ("wind.png",)),
        (False, True, False, ("measured.png",)),
        (False, False, True, ("links.png",)),
        (False, False, False, ()),
    ):
        out = tmp_path / "_".join(names or ("none",))
        log = _with_conditions(base, wind=wind, measured=measured, links=links)
        _check_pngs(make_plots(log, out), out, FIGURES + names)
        assert sorted(p.name for p in out.iterdir()) == sorted(FIGURES + names)
