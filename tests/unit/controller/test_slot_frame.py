"""Slots in the leader's turning frame (controller/slot_frame.py): the level turn's closed forms (the 3-D notes'
numbers: 30 m/s, R = 250 m, 20 m out 32.4 m/s, 20 m in 27.6 m/s), the feed-forward against finite differences
along a 3-D leader path, and a straight leader's slots flying its velocity exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.slot_frame import GRAVITY, coordinated_bank, rotation_about_vertical, slot_states
from testbed.scenario.leader_path import build_leader_path

EPS = np.finfo(float).eps
SLOTS = np.array([[0.0, -20.0, 0.0], [0.0, 20.0, 0.0], [-15.0, 10.0, 5.0], [20.0, 0.0, -3.0]])
"""Right of the leader (outward of a left turn), left of it (inward), behind-left-above, ahead-below."""


def _turning_leader(speed: float, radius: float, sign: float, t: np.ndarray):
    """A level circle from the origin heading +x, turning left (sign +1) or right (-1): closed forms."""
    w = sign * speed / radius
    chi = w * t
    p = np.column_stack([sign * radius * np.sin(chi), sign * radius * (1.0 - np.cos(chi)), np.zeros_like(t)])
    v = np.column_stack([speed * np.cos(chi), speed * np.sin(chi), np.zeros_like(t)])
    a = np.column_stack([-speed * w * np.sin(chi), speed * w * np.cos(chi), np.zeros_like(t)])
    return p, v, a, chi, np.full_like(t, w), np.zeros_like(t)


def test_the_leaders_frame_turns_counter_clockwise_seen_from_above():
    rot = rotation_about_vertical(np.array([math.pi / 2]))[0]
    assert np.allclose(rot @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)  # ahead, at chi = 90 deg, is +y (left)
    assert np.allclose(rot @ [0.0, 0.0, 1.0], [0.0, 0.0, 1.0])


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_in_a_level_turn_an_outer_slot_flies_faster_and_banks_as_its_radius_says(sign):
    speed, radius = 30.0, 250.0
    t = np.linspace(0.0, 30.0, 61)
    slots = SLOTS * np.array([1.0, sign, 1.0])  # mirrored: slots[0] is outward of the turn either way
    states = slot_states(*_turning_leader(speed, radius, sign, t), slots)
    slot_speed = np.linalg.norm(states.velocity, axis=-1)
    outward = -sign * slots[:, 1]  # d_y outward of the turn
    # a rigid frame turning at omega = V / R: the slot circles at radius R + d_out, at V (1 + d_out / R)
    expected = speed * (1.0 + outward / radius)
    assert np.allclose(slot_speed[:, :2], expected[None, :2], rtol=1e-12)
    assert slot_speed[0, 0] == pytest.approx(32.4, abs=1e-12) and slot_speed[0, 1] == pytest.approx(27.6, abs=1e-12)
    centre = np.array([0.0, sign * radius])
    r = np.hypot(*(states.position[:, :2, :2] - centre).transpose(2, 0, 1))
    assert np.allclose(r, radius + outward[:2], rtol=1e-12)
    # the leader banks 20 deg (the notes), the outer slot more, the inner less: tan(phi_i) = omega V_i / g
    omega = speed / radius
    assert math.degrees(math.atan(omega * speed / GRAVITY)) == pytest.approx(20.2, abs=0.05)
    bank = coordinated_bank(states.velocity, states.acceleration)
    assert np.allclose(bank[:, :2], -sign * np.arctan(omega * expected[:2] / GRAVITY), rtol=1e-12)
    # every slot's acceleration is centripetal, omega^2 times its distance from the centre
    dist = np.hypot(*(states.position[..., :2] - centre).transpose(2, 0, 1))
    assert np.allclose(np.linalg.norm(states.acceleration, axis=-1), omega**2 * dist, rtol=1e-12)
    assert np.allclose(slot_speed, omega * dist, rtol=1e-12)  # and every slot's speed omega times that distance


def test_the_feed_forward_matches_finite_differences_along_a_3d_leader_path():
    path = build_leader_path(
        {
            "initial_position_m": [0.0, 0.0, 50.0],
            "segments": [
                {"kind": "straight", "duration_s": 6.0},
                {"kind": "turn", "radius_m": 200.0, "angle_rad": 2.0, "direction": "left", "climb_rate_mps": 2.0},
                {"kind": "straight", "length_m": 300.0, "speed_mps": 34.0},
                {"kind": "orbit", "bank_rad": 0.45, "direction": "right", "circles": 1},
            ],
        }
    )

    def slots_at(t):
        leader = (path.position(t), path.velocity(t), path.acceleration(t))
        return slot_states(*leader, path.course(t), path.course_rate(t), path.course_acceleration(t), SLOTS)

    knots = np.concatenate([path.knots(), path.joins()])
    t = np.linspace(0.01, path.duration_s - 0.01, 2001)
    t = t[np.min(np.abs(t[:, None] - knots[None, :]), axis=1) > 0.01]  # derivatives have corners at the knots
    now = slots_at(t)
    # slot position: truncation h^2 / 6 |p_i'''|, where |p_i'''| <= j_bar + |d| (|chi'|^3 + 3 |chi'| |chi''| + ...) <
    # 3 + 25 * 0.01 here, and rounding 4 eps |p| / h; the leader's quadrature error cancels in the difference
    h = 1e-3
    fd = (slots_at(t + h).position - slots_at(t - h).position) / (2.0 * h)
    p_max = float(np.max(np.abs(now.position))) + 1.0
    tol = h**2 / 6.0 * (path.derivative_bounds().jerk_mps3 + 1.0) + 4.0 * EPS * p_max / h
    assert np.max(np.abs(fd - now.velocity)) <= tol
    # slot velocity (closed form): truncation h^2 / 6 |p_i''''| with the snap below 1 m/s^4, rounding 4 eps 40 / h
    h = 1e-4
    fd = (slots_at(t + h).velocity - slots_at(t - h).velocity) / (2.0 * h)
    assert np.max(np.abs(fd - now.acceleration)) <= 1e-6
    # slot acceleration against the second difference of slot position: Taylor's remainder gives h j_i / 3 with the
    # slot's jerk j_i <= j_bar + |d_h| (3 |chi'| |chi''| + |chi'|^3) (chi is quadratic on each piece), rounding
    # 4 eps |p| / h^2
    h = 1e-3
    fd2 = (slots_at(t + h).position - 2.0 * now.position + slots_at(t - h).position) / h**2
    rate, rate2 = np.abs(path.course_rate(t)).max(), np.abs(path.course_acceleration(t)).max()
    jerk = path.derivative_bounds().jerk_mps3 + np.hypot(SLOTS[:, 0], SLOTS[:, 1]).max() * (3 * rate * rate2 + rate**3)
    assert np.max(np.abs(fd2 - now.acceleration)) <= h * jerk / 3.0 + 4.0 * EPS * p_max / h**2
    # the omega' term matters in a roll: without it the acceleration is off by |chi''| |d| there, far above 1e-6
    in_roll = path.segment_kind(t) == "roll"
    assert in_roll.any()
    lean = (
        now.acceleration
        - slot_states(
            path.position(t),
            path.velocity(t),
            path.acceleration(t),
            path.course(t),
            path.course_rate(t),
            0.0 * t,
            SLOTS,
        ).acceleration
    )
    assert np.max(np.abs(lean[in_roll])) > 1e-3


def test_a_straight_leader_gives_each_slot_its_velocity_and_acceleration_exactly():
    path = build_leader_path(
        {
            "initial_course_rad": 0.7,
            "segments": [{"kind": "straight", "length_m": 600.0, "speed_mps": 38.0, "climb_rate_mps": 1.5}],
        }
    )
    t = np.linspace(0.0, path.duration_s, 101)
    v_l, a_l = path.velocity(t), path.acceleration(t)
    states = slot_states(
        path.position(t), v_l, a_l, path.course(t), path.course_rate(t), path.course_acceleration(t), SLOTS
    )
    assert np.array_equal(states.velocity, np.broadcast_to(v_l[:, None, :], states.velocity.shape))
    assert np.array_equal(states.acceleration, np.broadcast_to(a_l[:, None, :], states.acceleration.shape))
    rot = rotation_about_vertical(np.array([0.7]))[0]
    assert np.allclose(states.position - path.position(t)[:, None, :], (SLOTS @ rot.T)[None], atol=1e-12)


def test_inertial_slots_do_not_turn_with_the_leader():
    t = np.linspace(0.0, 20.0, 21)
    leader = _turning_leader(30.0, 250.0, 1.0, t)
    fixed = slot_states(*leader, SLOTS, rotating=False)
    assert np.array_equal(fixed.position, leader[0][:, None, :] + SLOTS[None])
    assert np.array_equal(fixed.velocity, np.broadcast_to(leader[1][:, None, :], fixed.velocity.shape))
    assert np.array_equal(fixed.acceleration, np.broadcast_to(leader[2][:, None, :], fixed.acceleration.shape))
    turning = slot_states(*leader, SLOTS)
    assert not np.allclose(turning.velocity[-1], fixed.velocity[-1])  # the option changes something


def test_shapes_are_checked():
    t = np.zeros(4)
    leader = _turning_leader(30.0, 250.0, 1.0, t)
    assert slot_states(*leader, SLOTS).position.shape == (4, 4, 3)
    with pytest.raises(ValueError, match=r"slots must be \(N, 3\)"):
        slot_states(*leader, SLOTS[:, :2])
    with pytest.raises(ValueError, match=r"must be \(K, 3\)"):
        slot_states(leader[0][:, :2], *leader[1:], SLOTS)
