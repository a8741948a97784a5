"""The 3-D plan (testbed/plan/three_d.py): assignment, 3-D clearances, b_i and c_i, the cross-track envelope."""

import math
from pathlib import Path

import numpy as np
import pytest

from fdm_bridge.simplified_3d import DEFAULT_BANK_LIMIT_RAD, DEFAULT_ROLL_TAU_S
from testbed.plan.flight_plan import plan_flight
from testbed.plan.formation import C_WITHIN_B
from testbed.plan.three_d import assign_3d, bank_lag_s, course_drift, segment_distances_3d
from testbed.scenario.leader_path import G
from testbed.scenario.loading import load_scenario

ROOT = Path(__file__).resolve().parents[4]
SCENARIOS_3D = sorted((ROOT / "scenarios" / "3d").glob("*.yaml"))


def _brute(p0, p1, q0, q1, k=401):
    """Distance of two segments by sampling s, t on a k x k grid, refined once around the best cell."""
    s = np.linspace(0.0, 1.0, k)
    a = p0 + s[:, None] * (p1 - p0)
    b = q0 + s[:, None] * (q1 - q0)
    d = np.linalg.norm(a[:, None] - b[None], axis=-1)
    i, j = np.unravel_index(np.argmin(d), d.shape)
    si = np.linspace(max(0, s[i] - 1 / k), min(1, s[i] + 1 / k), k)
    sj = np.linspace(max(0, s[j] - 1 / k), min(1, s[j] + 1 / k), k)
    a = p0 + si[:, None] * (p1 - p0)
    b = q0 + sj[:, None] * (q1 - q0)
    return float(np.linalg.norm(a[:, None] - b[None], axis=-1).min())


def test_segment_distance_3d_against_brute_force():
    rng = np.random.default_rng(3)
    for _ in range(60):
        pts = rng.normal(0.0, 10.0, (4, 3))
        if rng.random() < 0.2:  # parallel segments
            pts[3] = pts[2] + (pts[1] - pts[0]) * rng.uniform(0.2, 2.0)
        exact = segment_distances_3d(pts[[0, 2]], pts[[1, 3]])[0, 1]
        brute = _brute(*pts)
        # the refined grid's step is 2 L / k^2 (L <= 80 m): the sampled minimum lies within 1e-3 m above the exact
        assert exact <= brute + 1e-9
        assert brute - exact < 1e-3


def test_segment_distance_3d_separates_slots_that_differ_only_in_y():
    starts = np.array([[-20.0, 10.0, 0.0], [-20.0, -10.0, 0.0]])
    slots = np.array([[-10.0, 10.0, 0.0], [-10.0, -10.0, 0.0]])
    eps = segment_distances_3d(starts, slots)
    assert eps[0, 1] == pytest.approx(20.0) and math.isinf(eps[0, 0])
    crossing = segment_distances_3d(np.array([[0.0, -1, 0], [0.0, 1, 0]]), np.array([[0.0, 1, 0], [0.0, -1, 0]]))
    assert crossing[0, 1] == 0.0


def test_assignment_3d_is_the_least_sum_of_squares():
    rng = np.random.default_rng(0)
    starts = rng.normal(0, 20, (6, 3))
    slots = rng.normal(0, 20, (6, 3))
    slot = assign_3d(starts, slots, "capt")
    best = np.sum((starts - slots[slot]) ** 2)
    from itertools import permutations

    assert all(best <= np.sum((starts - slots[list(p)]) ** 2) + 1e-9 for p in permutations(range(6)))
    assert sorted(slot) == list(range(6))
    with pytest.raises(ValueError):
        assign_3d(starts, slots, "ray_scan")


def test_bank_lag_is_at_least_tau_and_small_beyond_it():
    lag = bank_lag_s()
    # tan is convex, so tan(phi_max u) <= u tan(phi_max) and the lag is at least tau; 35 deg is nearly linear
    # (0.3348 s measured, and by a 2e6-point trapezoid of the time integral to 1e-10 s)
    assert DEFAULT_ROLL_TAU_S <= lag < 1.15 * DEFAULT_ROLL_TAU_S
    assert lag == pytest.approx(0.334777, abs=1e-5)
    assert bank_lag_s(tau_s=0.0) == 0.0


def _simulate_drift(v, offset, tau, phi_max=DEFAULT_BANK_LIMIT_RAD, dt=1e-4):
    """The model the formula bounds: phi' = (phi_c - phi) / tau (phi = phi_c at once for tau = 0), phi_c at the
    limit turning back, chi' = -g tan(phi) / V, until the course offset is 0; returns the largest cross-track drift."""
    chi, phi, y = offset, 0.0, 0.0
    while chi > 0.0:
        phi = phi_max if tau == 0.0 else phi + dt * (phi_max - phi) / tau
        chi_dot = -G * math.tan(phi) / v
        y += v * math.sin(chi) * dt  # explicit Euler: error O(dt) on a drift of metres
        chi += chi_dot * dt
    return y


@pytest.mark.parametrize("offset_deg", [2.0, 5.0, 20.0, 45.0, 80.0])
def test_course_drift_against_the_closed_form_turn_and_the_bank_lag_model(offset_deg):
    v, off = 30.0, math.radians(offset_deg)
    r_min = v * v / (G * math.tan(DEFAULT_BANK_LIMIT_RAD))
    # tau = 0: a circle of radius R_min from course offset off back to the track: R_min (1 - cos off), exactly
    assert course_drift(np.array([v]), np.array([off]), tau_s=0.0)[0] == pytest.approx(r_min * (1 - math.cos(off)))
    assert _simulate_drift(v, off, 0.0) == pytest.approx(r_min * (1 - math.cos(off)), abs=v * 1e-4 + 1e-3)
    # tau = 0.3 s: an upper bound of the integrated model, within the course it turns during the lag
    bound = course_drift(np.array([v]), np.array([off]))[0]
    flown = _simulate_drift(v, off, DEFAULT_ROLL_TAU_S)
    assert flown <= bound + v * 1e-4
    # tight: it holds the course through the lag while the model already turns, at most omega_max T_lag in course
    # for about T_lag, so the gap stays below V omega_max T_lag^2 = g tan(phi_max) T_lag^2 = 0.77 m (0.17-0.34 m
    # measured from 2 to 20 deg, 0.08 m at 80 deg)
    lag = bank_lag_s()
    assert bound - flown < G * math.tan(DEFAULT_BANK_LIMIT_RAD) * lag * lag


@pytest.mark.parametrize("path", SCENARIOS_3D, ids=lambda p: p.name)
def test_3d_scenarios_plan_with_a_three_d_plan(path):
    plan = plan_flight(load_scenario(path), str(path))
    three = plan.three_d
    n = plan.scenario.n
    assert three is not None
    assert three.slots_m.shape == (n, 3) and three.starts_m.shape == (n, 3)
    assert three.start_course_rad.shape == (n,)
    assert np.all(three.lateral_bound_m >= three.lateral_bound_final_m)
    assert np.all(plan.formation.c > 0.0)
    assert np.all(plan.formation.c <= C_WITHIN_B * np.linalg.norm(plan.formation.b, axis=1) + 1e-12)
    assert plan.formation.b.shape == (n, 2)


def test_2d_plans_have_no_three_d():
    assert plan_flight(load_scenario(ROOT / "scenarios" / "paper_diamond.yaml")).three_d is None


def test_diamond_written_in_3d_plans_the_paper_diamond():
    """y = 0 and a straight leader: the 3-D plan's longitudinal geometry is the 2-D plan's (same leader, no sine)."""
    three = plan_flight(load_scenario(ROOT / "scenarios" / "3d" / "diamond_in_3d.yaml"))
    data = {
        "name": "d2",
        "leader": {"sine_omega_rad_s": 0.0},
        "followers": [
            {"position_m": [-8.0, -8.0], "slot_m": [2.5, -5.0]},
            {"position_m": [-10.0, 4.0], "slot_m": [2.5, 5.0]},
            {"position_m": [-12.0, 3.0], "slot_m": [-2.5, 0.0]},
            {"position_m": [-9.0, 12.0], "slot_m": [-2.5, 10.0]},
        ],
        "graph": {"pinned": [1], "edges": [[1, 2], [1, 3], [3, 4]]},
    }
    two = plan_flight(load_scenario(data))
    assert np.array_equal(three.formation.slot_numbers, two.formation.slot_numbers)
    np.testing.assert_allclose(three.formation.b, two.formation.b, atol=1e-12)
    np.testing.assert_allclose(three.formation.c, two.formation.c, rtol=1e-12)


def test_line_abreast_keeps_c_positive_and_the_envelope_holds_the_offset():
    """Slots that differ only in y, starts offset only across: the x-z projection would collapse (every segment
    on one point); the 3-D clearances keep c_i > 0 and b_i has the convergence threshold's length."""
    data = {
        "name": "abreast",
        "leader": {"initial_position_m": [0.0, 0.0, 50.0], "sine_omega_rad_s": 0.0},
        "assignment": "capt",
        "followers": [
            {"position_m": [-10.0, 25.0, 50.0], "slot_m": [-10.0, 10.0, 0.0], "course_rad": -0.2},
            {"position_m": [-10.0, -25.0, 50.0], "slot_m": [-10.0, -10.0, 0.0]},
        ],
    }
    plan = plan_flight(load_scenario(data))
    s = plan.scenario
    assert np.all(plan.formation.c > 0.0)
    np.testing.assert_allclose(np.linalg.norm(plan.formation.b, axis=1), s.convergence_threshold_m)
    lat = plan.three_d.lateral_bound_m
    drift = course_drift(np.array([30.0]), np.array([0.2]))[0]
    assert lat[0] == pytest.approx(15.0 + drift) and lat[1] == pytest.approx(15.0)


@pytest.mark.parametrize("frame", ["leader", "inertial"])
def test_the_slots_frame_on_a_leader_that_starts_on_another_course(frame):
    """The leader starts on course 90 deg (along +y).  A slot d: in the leader's frame (rotating) it lies at
    p_L + R(90 deg) d, in the inertial frame at p_L + d; each follower starts 12 m behind its slot along the leader's
    course (-y), so b_i = (-12, 0) and the cross-track offset is 0 in both frames."""
    chi0 = math.pi / 2
    slots = [(-10.0, 10.0, 0.0), (-10.0, -10.0, 0.0), (-20.0, 0.0, 5.0)]
    c, s = math.cos(chi0), math.sin(chi0)
    p_l = np.array([0.0, 0.0, 50.0])
    followers = []
    for d in slots:
        d = np.array(d)
        p_slot = p_l + (np.array([c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]]) if frame == "leader" else d)
        start = p_slot + np.array([12.0 * math.cos(chi0 + math.pi), 12.0 * math.sin(chi0 + math.pi), 0.0])
        followers.append({"position_m": start.tolist(), "slot_m": list(d)})
    path = {"initial_position_m": p_l.tolist(), "initial_course_rad": chi0, "segments": []}
    data = {"name": "course", "leader": {"path": path}, "assignment": "capt", "formation_frame": frame}
    plan = plan_flight(load_scenario({**data, "followers": followers}))
    assert plan.three_d.rotating == (frame == "leader")
    np.testing.assert_array_equal(plan.formation.slot_numbers, [1, 2, 3])
    np.testing.assert_allclose(plan.formation.b, [[-12.0, 0.0]] * 3, atol=1e-9)
    np.testing.assert_allclose(plan.three_d.slots_m, np.array(slots))
    np.testing.assert_allclose(plan.three_d.lateral_bound_m, plan.scenario.convergence_threshold_m)
