"""The 3-D pre-flight findings start_crossing and turn_acceleration (testbed.plan.preflight) and the generator's
derived start courses, bank rate and first straight (testbed.studies.formation_generator_3d)."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from testbed.plan.flight_plan import plan_flight
from testbed.plan.preflight import closest_approach, start_horizon_s
from testbed.scenario.leader_path import G
from testbed.scenario.loading import load_scenario
from testbed.scenario.three_d import wrap_angle
from testbed.studies.acceptance_3d import CONVERGE_BY_S
from testbed.studies.formation_generator_3d import MAX_COURSE_OFFSET_RAD, course_jitter, generate_formation_3d


def _pair(course_a, course_b, gap=5.0, speed=28.0):
    """Two followers line abreast ``gap`` apart (a on the left), 12 m behind their slots, on the given courses."""
    return {
        "name": "pair",
        "duration_s": 30.0,
        "assignment": "capt",
        "formation_frame": "leader",
        "leader": {
            "path": {
                "initial_position_m": [0.0, 0.0, 50.0],
                "speed_mps": speed,
                "segments": [{"kind": "straight", "duration_s": 30.0}],
            }
        },
        "followers": [
            {
                "position_m": [-17.0, 0.5 * gap, 50.0],
                "slot_m": [-5.0, 0.5 * gap, 0.0],
                "airspeed_mps": speed,
                "course_rad": course_a,
            },
            {
                "position_m": [-17.0, -0.5 * gap, 50.0],
                "slot_m": [-5.0, -0.5 * gap, 0.0],
                "airspeed_mps": speed,
                "course_rad": course_b,
            },
        ],
    }


def _codes(plan, code):
    return [f for f in plan.findings if f.code == code]


def test_the_start_horizon_is_three_lateral_time_constants():
    # tau_phi = 0.3 s, k_chi = 1 / (4 tau_phi): 3 (0.3 + 1.2) = 4.5 s
    assert start_horizon_s() == pytest.approx(4.5)


def test_a_crossing_pair_is_found_an_aligned_or_diverging_one_is_not():
    a = math.radians(20.0)
    # converging: 5 m apart, closing at 2 x 28 sin(20 deg) = 19.2 m/s -> within 1 m after (5 - 1) / 19.2 = 0.21 s
    (crossing,) = _codes(plan_flight(load_scenario(_pair(-a, a))), "start_crossing")
    assert crossing.level == "risky" and "followers 1 and 2" in crossing.message
    assert "relative speed 19.2 m/s" in crossing.message and "align their courses" in crossing.message
    for courses in ((0.1, 0.1), (a, -a)):  # aligned (any common course) and diverging
        (ok,) = _codes(plan_flight(load_scenario(_pair(*courses))), "start_crossing")
        assert ok.level == "ok", ok.line()


def test_closest_approach_respects_the_horizon():
    # head-on 100 m apart at 10 m/s each: they meet at t = 5 s, outside a 4.5 s horizon (10 m apart then) and
    # inside a 6 s one
    p = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]])
    v = np.array([[10.0, 0.0, 0.0], [-10.0, 0.0, 0.0]])
    d, t = closest_approach(p, v, 4.5)
    assert d[0, 1] == pytest.approx(10.0) and t[0, 1] == pytest.approx(4.5)
    d, t = closest_approach(p, v, 6.0)
    assert d[0, 1] == pytest.approx(0.0, abs=1e-12) and t[0, 1] == pytest.approx(5.0)


def _with_bank_rate(s, rate):
    limits = dataclasses.replace(s.leader.path.limits, max_bank_rate_rad_s=rate)
    path = dataclasses.replace(s.leader.path, limits=limits)
    return dataclasses.replace(s, leader=dataclasses.replace(s.leader, path=path))


def test_the_measured_s_turn_at_15_deg_s_is_flagged_and_its_remedy_clears_it():
    # seed 1 (an S-turn on R = 578 m at 23.9 m/s, 13 line abreast: slots +-30 m across) rolled at the path's default
    # 15 deg/s, as the generator drew it before it derived the bank rate: the outer slot must change speed at about
    # d_y g phi_rate / V = 30 x 9.81 x 0.2618 / 23.9 = 3.2 m/s^2 in the reversal (its follower fell 4 m behind in
    # flight), against ~0.7 m/s^2 of idle-thrust drag
    generated = generate_formation_3d(1)
    assert generated.name == "generated3d_s_turn_line_abreast_n13_s1"
    assert all(f.level == "ok" for f in _codes(plan_flight(generated), "turn_acceleration"))
    s = _with_bank_rate(generated, math.radians(15.0))
    risky = [f for f in _codes(plan_flight(s), "turn_acceleration") if f.level == "risky"]
    assert risky, "the 15 deg/s S-turn should ask more than the airframe's along-track authority"
    worst = max(float(re.search(r"must \w+ ([\d.]+) m/s\^2", f.message).group(1)) for f in risky)
    v = s.leader.path.speed_mps
    # the exact a_t adds the steady turn's omega x (omega x d) and the slot's own speed: within 10 % of the ramp term
    assert worst == pytest.approx(30.0 * G * math.radians(15.0) / v, rel=0.10)
    rates = {float(m) for f in risky for m in re.findall(r"max_bank_rate_rad_s <= ([\d.]+) rad/s", f.message)}
    (rate,) = rates  # one remedy for the formation
    assert rate < math.radians(15.0)
    cleared = _codes(plan_flight(_with_bank_rate(s, rate)), "turn_acceleration")
    assert [f.level for f in cleared] == ["ok"], [f.line() for f in cleared]


@pytest.mark.parametrize("seed", range(6))
def test_generated_formations_start_aligned_roll_gently_and_turn_after_40_s(seed):
    s = generate_formation_3d(
        seed,
        kind=("s_turn", "turn", "orbit", "waypoints", "climbing_turn", "turn")[seed],
        shape="line_abreast" if seed % 2 == 0 else None,
    )
    plan = plan_flight(s)
    for code in ("start_crossing", "turn_acceleration"):
        assert all(f.level == "ok" for f in _codes(plan, code)), [f.line() for f in _codes(plan, code)]
    course = np.array([f.course_rad for f in s.followers])
    chi0 = s.leader.path.initial_course_rad
    assert np.all(np.abs(wrap_angle(course - chi0)) <= MAX_COURSE_OFFSET_RAD + 1e-12)
    jitter = course_jitter(s.leader.path.speed_mps, 5.0, s.collision_radius_m)
    assert 0.0 < jitter < math.radians(1.0)
    assert float(np.ptp(wrap_angle(course - course[0]))) <= 2.0 * jitter + 1e-12
    # nothing turns (no roll-in either) before the acceptance's 40 s of convergence
    t = np.linspace(0.0, CONVERGE_BY_S, 401)
    assert np.all(np.abs(plan.three_d.path.course_rate(t)) < 1e-12)
