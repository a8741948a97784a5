"""`formation bench --quick` produces its figures, and generated formations are valid and well spaced.

No timing is asserted: the bench's numbers depend on the machine and its load.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from controller.assignment import assign, min_segment_distance
from testbed.scenario.loading import load_scenario, scenario_to_yaml
from testbed.scenario.validation import validate
from testbed.studies.formation_generator import formation_points, generate_formation, lattice_shape

PHASES = ("plant", "bridge", "controller", "logging")


def _positive(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0


def _check_run(r, plant, where):
    """One full-run figure set (a paper entry or a scaling row)."""
    for key in ("wall_s", "total_s", "rtf", "rtf_total", "duration_s", "repetitions", "ticks", "n"):
        assert _positive(r[key]), (where, key, r.get(key))
    for key in ("us_per_tick", "us_per_tick_per_follower"):
        for p in PHASES:
            v = r[key][p]
            assert isinstance(v, float) and math.isfinite(v) and v >= 0, (where, key, p, v)
        for p in ("plant", "controller", "logging"):  # the simplified plant has no bridge: 0 there
            if p == "plant" and r.get("fused"):  # integrated inside the compiled loop: counted in controller
                assert r[key][p] == 0.0, (where, key, p)
                continue
            assert r[key][p] > 0, (where, key, p)
    assert r["flew"] is True, (where, r.get("messages"))
    if plant == "jsbsim" and not r.get("memory_run"):
        assert _positive(r["floor_s"]) and _positive(r["us_per_fdm_step"]), where
        # the loop does the floor's FDM steps and more, so the overhead is > 0 but for timing noise:
        # only finiteness is asserted
        assert isinstance(r["overhead"], float) and math.isfinite(r["overhead"]), where
    else:
        assert r["floor_s"] is None and r["overhead"] is None, where


def _check_three_d(res, stdout):
    """The 3-D / 2-D figures (measure_three_d): both pairs on both plants, each side's phases per follower-tick,
    the ratio the median of the rounds' ratios, the goal judged on the like-for-like pair."""
    three_d = res["three_d"]
    reps = res["plan"]["three_d_repetitions"]
    assert three_d["repetitions"] == reps and three_d["duration_s"] == res["plan"]["three_d_s"]
    pairs = three_d["pairs"]
    assert [(p["scenario_2d"], p["scenario_3d"], p["like_for_like"]) for p in pairs] == [
        ("paper_diamond", "diamond_in_3d", True),
        ("paper_diamond", "orbit", False),
    ]
    for pair in pairs:
        assert pair["n_2d"] == pair["n_3d"] == 4
        assert set(pair["plants"]) == {"jsbsim", "simplified"}
        for plant, r in pair["plants"].items():
            where = (pair["scenario_3d"], plant)
            assert r["flew"] is True and r["ticks"] > 0, where
            for side in ("2d", "3d"):
                pf = r[f"us_per_follower_tick_{side}"]
                assert all(isinstance(pf[k], float) and math.isfinite(pf[k]) and pf[k] >= 0 for k in pf), where
                assert _positive(pf["loop"]) and _positive(pf["controller"]) and _positive(pf["logging"]), where
                fused = r[f"fused_{side}"]
                assert fused == (plant == "simplified"), where  # the simplified plant steps in the compiled loop
                assert (pf["plant"] == 0.0) if fused else _positive(pf["plant"]), where
            assert len(r["round_ratios"]) == reps and all(_positive(x) for x in r["round_ratios"]), where
            assert r["ratio"] == pytest.approx(float(np.median(r["round_ratios"]))), where
            assert _positive(r["phase_ratios"]["loop"]), where
    for plant in ("jsbsim", "simplified"):
        goal = res["goals"][f"three_d_ratio_{plant}"]
        assert goal["value"] == pairs[0]["plants"][plant]["ratio"] and goal["threshold"] == 1.3
        assert goal["comparison"] == "<=" and goal["met"] == (goal["value"] <= 1.3)
    assert (
        "3-D loop against the 2-D loop" in stdout and "| diamond, y = 0 twin | jsbsim | 3-D diamond_in_3d |" in stdout
    )


@pytest.mark.slow
def test_bench_quick_produces_its_figures(tmp_path):
    out = tmp_path / "bench.json"
    proc = subprocess.run(
        [sys.executable, "-m", "testbed.cli.main", "bench", "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "| paper_diamond | 4 | jsbsim |" in proc.stdout and "assignment [s]" in proc.stdout
    res = json.loads(out.read_text())

    assert res["quick"] is True
    m = res["machine"]
    for key in ("cpu_count", "platform", "python", "numpy", "jsbsim"):
        assert m[key], key

    for plant in ("jsbsim", "simplified"):
        _check_run(res["paper"][plant], plant, f"paper.{plant}")
    assert _positive(res["paper"]["simplified"]["speedup_vs_jsbsim"])

    rows = res["scaling"]
    seen = {(r["n"], r["plant"]) for r in rows if not r.get("memory_run")}
    assert seen == {(n, p) for n in (4, 16, 64, 256) for p in ("jsbsim", "simplified")}
    for r in rows:
        for key in ("n", "plant", "wall_s", "floor_s", "overhead", "rtf", "peak_mib", "duration_s"):
            assert key in r, (r["n"], r["plant"], key)
        _check_run(r, r["plant"], f"scaling n = {r['n']} {r['plant']}")
        if r.get("memory_run"):
            assert r["n"] == 256 and _positive(r["peak_mib"])
        else:
            assert r["peak_mib"] is None

    for method in ("ray_scan", "hungarian"):
        assert set(res["assignment"][method]) == {"100", "1000"}
        assert all(_positive(v) for v in res["assignment"][method].values()), method

    _check_three_d(res, proc.stdout)

    mem = res["memory"]
    assert mem["n"] == 256 and _positive(mem["duration_s"]) and _positive(mem["peak_mib"])
    # --quick flies no sweep (QUICK.campaign_runs = 0): its goals are not measured, every other one is judged
    campaign = {k for k in res["goals"] if k.startswith("campaign_")}
    assert campaign == {"campaign_speedup", "campaign_scheduling"} and "campaign" not in res
    assert all(res["goals"][k]["met"] is None for k in campaign)
    assert all(g["met"] in (True, False) for k, g in res["goals"].items() if k not in campaign)


@pytest.mark.parametrize("n", [1, 2, 4, 16, 64, 256])
def test_generated_formation_is_valid_and_well_spaced(n):
    sc = generate_formation(n, seed=0)
    validate(sc, "generated")  # Assumptions 2-3, graph, envelope (generate_formation checks too)
    assert sc.n == n and sc.duration_s == 60.0 and sc.origin_altitude_m == 400.0
    assert all(f.airspeed_mps == 30.0 and f.gamma_rad == 0.0 for f in sc.followers)

    starts, slots = sc.initial_positions_lfrf(), sc.slot_offsets()
    slot = assign(starts, slots, method="ray_scan")  # Algorithm 1 raises if the assumptions fail
    assert sorted(slot.tolist()) == list(range(n))
    assert slot.tolist() == list(range(n))  # the lattice is laid out so that Algorithm 1 pairs cell to cell
    targets = slots[slot]
    # each start `lead` from its slot (the default 20 m, or the lattice depth plus a spacing when deeper:
    # 21 m for n = 256), within the jitter (0.1 of the 3 m column pitch per axis)
    pitch, cols = lattice_shape(n)
    lead = max(20.0, 3.0 * cols)
    dist = np.hypot(*(targets - starts).T)
    assert np.all(np.abs(dist - lead) < 1.0), dist
    # vertical spread within +-3.75 sqrt(n) m (+-60 m for n = 256), plus the jitter
    assert np.all(np.abs(starts[:, 1]) <= 3.75 * math.sqrt(n) + 0.31)
    if n > 1:
        eps = min_segment_distance(starts, targets)
        # parallel paths one level pitch apart, jitter 0.1 pitch per end: eps >= 0.5 pitch with margin;
        # the pitch is 3 m for n <= 4 and 0.47 m for n = 256 (every path crosses x = -10 m, so 256 paths in
        # +-60 m cannot be further apart than 120 / 255 m)
        assert eps.min() >= 0.5 * pitch and eps.min() >= 0.2, eps.min()
        # followers (and slots) at least 2 collision radii apart
        for pts in (starts, slots):
            d = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
            d[np.arange(n), np.arange(n)] = np.inf
            assert d.min() > 2.0 * sc.collision_radius_m, d.min()
    # graph: a tree rooted at the leader; only follower 1 hears it
    assert sc.graph.pinned == (1,) and len(sc.graph.edges) == n - 1
    assert sorted(r for _, r in sc.graph.edges) == list(range(2, n + 1))


def test_generated_formation_is_seeded_and_round_trips():
    a, b, c = generate_formation(16, seed=3), generate_formation(16, seed=3), generate_formation(16, seed=4)
    assert a == b and a != c
    assert load_scenario(yaml.safe_load(scenario_to_yaml(a))) == a
    s1, _ = formation_points(1000, seed=0)  # the assignment bench's size: the generator copes
    assert s1.shape == (1000, 2)
    flat = generate_formation(4, leader_sine=False)
    assert flat.leader.sine_omega_rad_s == 0.0


@pytest.mark.slow
def test_bench_animate_counts_the_frames_in_its_files():
    from testbed.studies.bench import format_animation, machine_info, measure_animation

    # 4 s at 10x, 25 fps: frames at 0, 0.4, ..., 4 s; no timing is asserted, only that there are figures
    a = measure_animation(duration_s=4.0, speed=10.0, repetitions=1)
    assert a["flew"] is True
    for kind in ("mp4", "gif"):
        r = a[kind]
        assert r["file"] == f".{kind}" and r["frames"] == 11 and r["bytes"] > 0, (kind, r)
        assert _positive(r["wall_s"]) and r["reps_s"] == [r["wall_s"]]
    assert a["goal"]["value"] is None and a["goal"]["met"] is None  # the goal is the 60 s flight's, not this
    text = format_animation({"machine": machine_info(), "animation": a})
    assert "| MP4 |" in text and "| GIF |" in text
    assert "animation of paper_diamond, 60 s at 10x, render time [s]: - < 60: not measured" in text
