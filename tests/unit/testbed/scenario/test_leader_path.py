"""The 3-D leader path (testbed/scenario/leader_path.py) against closed forms: the coordinated turn (Beard and McLain
2012, ch. 9), the helix, its derivatives against finite differences, continuity at the joins with the bank rate
bounded, waypoint lists, and the one-line refusals of what the airframe cannot fly.

Frames (docs/three-d.md): x forward, y left, z up; chi from +x towards +y; phi > 0 right wing down, so a right turn
has chi' = -g tan(phi) / V < 0.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from controller.errors import ConfigError
from testbed.scenario.leader_path import (
    G,
    LeaderPath,
    LeaderPathSpec,
    PathLimits,
    build_leader_path,
    minimum_turn_radius,
    ned_course,
    to_ned,
)
from testbed.scenario.schema import build, to_plain

EPS = np.finfo(float).eps


def _path(*segments, position=(0.0, 0.0, 0.0), speed=30.0, course=0.0, **limits):
    data = {"initial_position_m": list(position), "speed_mps": speed, "initial_course_rad": course}
    data["segments"] = [dict(s) for s in segments]
    if limits:
        data["limits"] = limits
    return build_leader_path(data)


MIXED = (
    {"kind": "straight", "duration_s": 8.0},
    {"kind": "turn", "radius_m": 250.0, "angle_rad": 1.2, "direction": "left"},
    {"kind": "straight", "length_m": 400.0, "speed_mps": 36.0, "climb_rate_mps": 2.0},
    {"kind": "orbit", "bank_rad": 0.4, "direction": "right", "circles": 1, "climb_rate_mps": -1.5},
    {"kind": "straight", "duration_s": 12.0, "speed_mps": 30.0},
    {"kind": "turn", "bank_rad": 0.3, "angle_rad": 2.0, "direction": "left"},
    {"kind": "straight", "duration_s": 10.0},
)
"""Every kind of join: straight -> turn, turn -> climbing straight with a speed change, -> descending orbit the other
way, -> a speed change back, -> a level turn, -> straight."""


def _away_from(knots: np.ndarray, t: np.ndarray, margin: float) -> np.ndarray:
    """The times of ``t`` at least ``margin`` from every knot (where a derivative may have a corner)."""
    if knots.size == 0:
        return t
    return t[np.min(np.abs(t[:, None] - knots[None, :]), axis=1) > margin]


# --------------------------------------------------------------------------------------------------------------
# the coordinated turn and the helix, against closed forms
# --------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("speed", "radius", "direction"), [(30.0, 250.0, "left"), (25.0, 140.0, "right")])
def test_a_level_orbit_has_its_radius_period_bank_and_load_factor(speed, radius, direction):
    # the path starts in its first segment's state (already banked), so the circle is exact from t = 0
    path = _path({"kind": "orbit", "radius_m": radius, "direction": direction, "circles": 1}, speed=speed)
    sign = 1.0 if direction == "left" else -1.0
    assert path.duration_s == pytest.approx(2.0 * math.pi * radius / speed, rel=1e-12)
    t = np.linspace(0.0, path.duration_s, 601)
    p = path.position(t)
    centre = np.array([0.0, sign * radius])  # to the left (+y) of a left turn heading +x
    # 1e-9 m: the quadrature is exact to rounding on sub-intervals of 0.05 rad, and the sum of about 130 of them
    # rounds to about 130 eps 250 m = 7e-12 m (measured: 9e-14 m); a margin of 100
    assert np.max(np.abs(np.hypot(*(p[:, :2] - centre).T) - radius)) < 1e-9
    assert np.allclose(p[-1], p[0], atol=1e-9)
    assert np.max(np.abs(p[:, 2])) == 0.0
    phi = math.atan(speed**2 / (G * radius))
    assert np.allclose(path.bank(t), sign * -phi, rtol=1e-12)  # right turn: phi > 0 (right wing down)
    assert np.allclose(path.course_rate(t), sign * speed / radius, rtol=1e-12)
    assert np.allclose(path.load_factor(t), 1.0 / math.cos(phi), rtol=1e-12)
    assert np.allclose(np.hypot(*path.velocity(t)[:, :2].T), speed, rtol=1e-12)
    assert np.allclose(np.linalg.norm(path.acceleration(t), axis=1), speed**2 / radius, rtol=1e-12)
    # closed form of the arc: x = R sin(chi), y = sign R (1 - cos(chi))
    chi = speed * t / radius
    assert np.allclose(p[:, 0], radius * np.sin(chi), atol=1e-9)
    assert np.allclose(p[:, 1], sign * radius * (1.0 - np.cos(chi)), atol=1e-9)


def test_the_signs_a_right_turn_banks_right_wing_down_and_decreases_the_course():
    right = _path({"kind": "turn", "bank_rad": 0.3, "angle_rad": 1.0, "direction": "right"})
    t = np.array([0.0, right.duration_s])
    assert right.bank(t)[0] == pytest.approx(0.3, rel=1e-12)
    assert right.course(t)[1] == pytest.approx(-1.0, rel=1e-12)
    assert right.course_rate(t)[0] == pytest.approx(-G * math.tan(0.3) / 30.0, rel=1e-12)  # chi' = -g tan(phi) / V
    assert right.position(t)[1, 1] < 0.0  # to the right of +x is -y
    left = _path({"kind": "turn", "bank_rad": 0.3, "angle_rad": 1.0, "direction": "left"})
    assert left.bank(0.0) == pytest.approx(-0.3, rel=1e-12) and left.position(left.duration_s)[1] > 0.0


@pytest.mark.parametrize("heading_deg", [0.0, 90.0, 237.0])
def test_in_ned_a_right_turn_at_positive_bank_increases_the_course(heading_deg):
    # the closed form of the notes: NED has z down and chi clockwise from north, chi_ned' = g tan(phi) / V
    path = _path({"kind": "orbit", "bank_rad": 0.3, "direction": "right", "duration_s": 20.0}, course=0.4)
    t = np.linspace(0.0, 20.0, 41)
    v_ned = to_ned(path.velocity(t), heading_deg)
    course_ned = np.mod(np.arctan2(v_ned[:, 1], v_ned[:, 0]), 2.0 * math.pi)
    assert np.allclose(np.unwrap(course_ned), np.unwrap(ned_course(path.course(t), heading_deg)), atol=1e-12)
    rate = np.diff(np.unwrap(course_ned)) / np.diff(t)
    assert np.all(path.bank(t) > 0.0)
    assert np.allclose(rate, G * np.tan(0.3) / 30.0, rtol=1e-9)
    # the x axis points at heading_deg, y (left) at heading_deg - 90, z up is -down
    axes = to_ned(np.eye(3), heading_deg)
    psi = math.radians(heading_deg)
    assert np.allclose(axes[0], [math.cos(psi), math.sin(psi), 0.0], atol=1e-15)
    assert np.allclose(axes[1], [math.cos(psi - math.pi / 2), math.sin(psi - math.pi / 2), 0.0], atol=1e-15)
    assert np.allclose(axes[2], [0.0, 0.0, -1.0])
    assert np.linalg.det(axes) == pytest.approx(1.0)  # both frames right-handed


def test_a_helix_climbs_at_its_rate_on_a_circle_of_its_radius():
    speed, climb, radius = 30.0, 3.0, 200.0
    path = _path({"kind": "orbit", "radius_m": radius, "direction": "left", "circles": 2, "climb_rate_mps": climb})
    v_h = math.sqrt(speed**2 - climb**2)
    assert path.duration_s == pytest.approx(2 * 2.0 * math.pi * radius / v_h, rel=1e-12)
    t = np.linspace(0.0, path.duration_s, 801)
    p = path.position(t)
    assert np.allclose(p[:, 2], climb * t, rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(np.hypot(p[:, 0], p[:, 1] - radius) - radius)) < 1e-9  # as for the level orbit
    assert np.allclose(np.linalg.norm(path.velocity(t), axis=1), speed, rtol=1e-12)
    # gamma constant: L cos(phi) = m g cos(gamma), chi' = g tan(phi) / V, so tan(phi) = V V_h / (g R)
    phi = math.atan(speed * v_h / (G * radius))
    assert np.allclose(path.bank(t), -phi, rtol=1e-12)
    assert np.allclose(path.load_factor(t), (v_h / speed) / math.cos(phi), rtol=1e-12)


def test_a_turn_changes_the_course_by_its_angle_exactly_through_its_roll_in_and_out():
    angle = 1.3
    path = _path(
        {"kind": "straight", "duration_s": 5.0},
        {"kind": "turn", "radius_m": 200.0, "angle_rad": angle, "direction": "left"},
        {"kind": "straight", "duration_s": 5.0},
    )
    # the centred ramps have the integral of the steps they replace (docs/three-d.md): exact up to rounding
    assert path.course(path.duration_s) == pytest.approx(angle, abs=1e-12)
    kinds = path.segment_kind(np.linspace(0.0, path.duration_s, 2001))
    runs = [k for i, k in enumerate(kinds) if i == 0 or k != kinds[i - 1]]
    assert runs == ["straight", "roll", "turn", "roll", "straight"]
    # each roll lasts tan(phi) / phi_rate_max: at constant speed tan(phi) = -V chi' / g ramps at the bank-rate limit
    phi = math.atan(30.0**2 / (G * 200.0))
    roll = np.diff(path.knots())[0]
    assert roll == pytest.approx(math.tan(phi) / PathLimits().max_bank_rate_rad_s, rel=1e-12)


def test_an_orbit_of_whole_circles_comes_back_to_its_course_and_for_a_duration_flies_that_long():
    circles = _path(
        {"kind": "straight", "duration_s": 5.0},
        {"kind": "orbit", "radius_m": 300.0, "direction": "right", "circles": 3},
        {"kind": "straight", "duration_s": 5.0},
    )
    assert circles.course(circles.duration_s) == pytest.approx(-6.0 * math.pi, abs=1e-11)
    timed = _path({"kind": "orbit", "radius_m": 300.0, "direction": "right", "duration_s": 42.0})
    assert timed.duration_s == 42.0


def test_a_speed_change_is_linear_between_the_roll_windows_and_keeps_the_length():
    path = _path({"kind": "straight", "length_m": 500.0, "speed_mps": 36.0})
    t = np.linspace(0.0, path.duration_s, 101)
    # the length of a linear change from V0 to V1 is T (V0 + V1) / 2
    assert path.duration_s == pytest.approx(500.0 / 33.0, rel=1e-12)
    assert np.allclose(path.speed(t), 30.0 + 6.0 * t / path.duration_s, rtol=1e-12)
    assert path.position(path.duration_s)[0] == pytest.approx(500.0, abs=1e-9)
    assert np.allclose(path.acceleration(t[:-1])[:, 0], 6.0 / path.duration_s, rtol=1e-12)


# --------------------------------------------------------------------------------------------------------------
# derivatives and continuity
# --------------------------------------------------------------------------------------------------------------


def test_velocity_and_acceleration_match_central_differences_of_position_and_velocity():
    path = _path(*MIXED)
    bounds = path.derivative_bounds()
    t = _away_from(np.concatenate([path.knots(), path.joins()]), np.linspace(0.01, path.duration_s - 0.01, 3001), 0.01)
    p_max = float(np.max(np.abs(path.position(t)))) + 1.0
    # central difference: truncation h^2 / 6 |p'''| <= h^2 / 6 j_bar, rounding about 4 eps |p| / h (the quadrature's
    # own error is smooth in t and cancels in the difference to far below both)
    h = 1e-3
    fd = (path.position(t + h) - path.position(t - h)) / (2.0 * h)
    tol_v = h**2 / 6.0 * bounds.jerk_mps3 + 4.0 * EPS * p_max / h
    assert np.max(np.abs(fd - path.velocity(t))) <= tol_v
    # the velocity is closed form: truncation h^2 / 6 |p''''|, the snap, below V (chi'^3 + 3 chi' chi'') + ... < 1 on
    # this path, so 1e-6 is a generous bound on it and on rounding (4 eps 36 / h = 3e-10)
    h = 1e-4
    fd = (path.velocity(t + h) - path.velocity(t - h)) / (2.0 * h)
    assert np.max(np.abs(fd - path.acceleration(t))) <= 1e-6
    # and against the second difference of position: Taylor's remainder bounds its error by h j_bar / 3 (rigorous
    # from the jerk bound), rounding by 4 eps |p| / h^2
    h = 1e-3
    fd2 = (path.position(t + h) - 2.0 * path.position(t) + path.position(t - h)) / h**2
    assert np.max(np.abs(fd2 - path.acceleration(t))) <= h * bounds.jerk_mps3 / 3.0 + 4.0 * EPS * p_max / h**2
    h = 1e-4
    fd = (path.course(t + h) - path.course(t - h)) / (2.0 * h)
    assert np.max(np.abs(fd - path.course_rate(t))) <= 1e-9  # chi is a quadratic on each piece: rounding only
    assert np.max(np.abs(np.linalg.norm(path.velocity(t), axis=1) - path.speed(t))) < 1e-12


def test_position_velocity_course_and_bank_are_continuous_at_every_join_and_the_bank_rate_is_bounded():
    path = _path(*MIXED)
    limits = PathLimits()
    bounds = path.derivative_bounds()
    instants = np.concatenate([path.knots(), path.joins()])
    assert instants.size > 20
    dt = 1e-6
    before, after = instants - dt, instants + dt
    step = 2.0 * dt * (1.0 + 1e-6)
    assert np.all(np.linalg.norm(path.position(after) - path.position(before), axis=1) <= 45.0 * step + 1e-9)
    assert np.all(
        np.linalg.norm(path.velocity(after) - path.velocity(before), axis=1) <= bounds.acceleration_mps2 * step
    )
    r_max = np.max(np.abs(path.course_rate(np.linspace(0.0, path.duration_s, 10001))))
    assert np.all(np.abs(path.course(after) - path.course(before)) <= r_max * step + 1e-12)
    assert np.all(np.abs(path.bank(after) - path.bank(before)) <= limits.max_bank_rate_rad_s * step + 1e-12)
    # over the whole path, the bank changes at most phi_rate_max dt in dt, and the limit is what the roll-in flies
    grid = np.arange(0.0, path.duration_s, 1e-3)
    rate = np.abs(np.diff(path.bank(grid))) / 1e-3
    assert rate.max() <= limits.max_bank_rate_rad_s * (1.0 + 1e-9)
    assert rate.max() >= 0.99 * limits.max_bank_rate_rad_s
    # the acceleration jumps only where a speed ramp or a climb transition starts or ends, by at most the bound
    jump = np.linalg.norm(path.acceleration(after) - path.acceleration(before), axis=1)
    assert jump.max() <= bounds.acceleration_jump_mps2 + bounds.jerk_mps3 * step


def test_the_derivative_bounds_hold_and_are_tight_where_one_term_acts():
    path = _path(*MIXED)
    bounds = path.derivative_bounds()
    t = np.linspace(1e-3, path.duration_s - 1e-3, 20001)
    a = path.acceleration(t)
    assert np.max(np.linalg.norm(a, axis=1)) <= bounds.acceleration_mps2
    good = _away_from(path.knots(), t, 2e-4)
    h = 1e-4
    jerk = np.linalg.norm(path.acceleration(good + h) - path.acceleration(good - h), axis=1) / (2.0 * h)
    assert np.max(jerk) <= bounds.jerk_mps3 * (1.0 + 1e-6)
    # a level orbit alone: |a| = V^2 / R and |j| = V^3 / R^2 exactly
    orbit = _path({"kind": "orbit", "radius_m": 250.0, "direction": "left", "circles": 1})
    exact = orbit.derivative_bounds()
    assert exact.acceleration_mps2 == pytest.approx(30.0**2 / 250.0, rel=1e-12)
    assert exact.jerk_mps3 == pytest.approx(30.0**3 / 250.0**2, rel=1e-12)
    assert exact.acceleration_jump_mps2 == 0.0


# --------------------------------------------------------------------------------------------------------------
# waypoint lists
# --------------------------------------------------------------------------------------------------------------


def test_a_waypoint_rectangle_returns_to_its_start_on_the_lines_through_its_waypoints():
    corners = [[600.0, 0.0], [600.0, 400.0], [0.0, 400.0], [0.0, 0.0]]
    path = _path({"kind": "waypoints", "radius_m": 150.0, "waypoints_m": corners})
    end = path.position(path.duration_s)
    # the legs are lengthened by each corner's shift (docs/three-d.md); what is left is rounding (measured 3e-13 m;
    # the corner's shift is itself integrated to rounding), 1e-9 m a wide margin
    assert np.linalg.norm(end) < 1e-9
    assert path.course(path.duration_s) == pytest.approx(1.5 * math.pi, abs=1e-12)
    t = np.linspace(0.0, path.duration_s, 4001)
    p = path.position(t)[path.segment_kind(t) == "straight"]
    off_lines = np.min(np.abs(np.stack([p[:, 0], p[:, 0] - 600.0, p[:, 1], p[:, 1] - 400.0])), axis=0)
    assert off_lines.max() < 1e-9
    # without the legs lengthened it would miss its start by 1.8 m (each corner shifts the path 1.84 m along its
    # bisector at 30 m/s, 150 m and 15 deg/s), so the first assertion can fail
    assert path.derivative_bounds().acceleration_mps2 == pytest.approx(30.0**2 / 150.0, rel=1e-12)


def test_a_waypoint_list_after_a_turn_starts_on_its_course():
    path = _path(
        {"kind": "turn", "radius_m": 200.0, "angle_rad": math.pi / 2, "direction": "left"},
        {"kind": "waypoints", "radius_m": 150.0, "waypoints_m": [[200.0, 800.0], [-400.0, 800.0]]},
    )
    assert np.allclose(path.position(path.duration_s)[:2], [-400.0, 800.0], atol=1e-9)  # rounding only
    assert path.course(path.duration_s) == pytest.approx(math.pi, abs=1e-12)


# --------------------------------------------------------------------------------------------------------------
# refusals
# --------------------------------------------------------------------------------------------------------------


def test_a_turn_tighter_than_the_bank_limit_is_refused_with_the_radius_that_would_fly():
    r_min = 30.0**2 / (G * math.tan(math.radians(35.0)))  # 900 / (9.80665 tan 35 deg) = 131.07 m
    assert minimum_turn_radius(30.0, PathLimits()) == pytest.approx(r_min, rel=1e-12)
    segments = [
        {"kind": "straight", "duration_s": 5.0},
        {"kind": "straight", "duration_s": 5.0},
        {"kind": "turn", "radius_m": 100.0, "angle_rad": 1.0, "direction": "left"},
    ]
    with pytest.raises(ConfigError) as exc:
        build_leader_path({"segments": segments}, source="s.yaml")
    text = str(exc.value)
    assert text.startswith("s.yaml: leader.path.segments[2].radius_m = 100.0: ") and "\n" not in text
    assert f"R_min = V^2 / (g tan(phi_max)) = {r_min:.1f} m" in text and "131.1 m" in text
    for factor, flies in ((1.0001, True), (0.9999, False)):
        segments[2]["radius_m"] = r_min * factor
        try:
            build_leader_path({"segments": segments})
            flew = True
        except ConfigError:
            flew = False
        assert flew is flies


def test_the_load_factor_limit_tightens_the_bank_limit():
    limits = {"max_load_factor": 1.1}
    phi = math.acos(1.0 / 1.1)  # n = 1 / cos(phi) level
    r_min = 30.0**2 / (G * math.tan(phi))
    with pytest.raises(ConfigError, match=rf"segments\[0\]\.bank_rad = 0\.5: .* R_min .* = {r_min:.1f} m"):
        _path({"kind": "turn", "bank_rad": 0.5, "angle_rad": 1.0, "direction": "left"}, **limits)
    path = _path({"kind": "turn", "radius_m": r_min * 1.0001, "angle_rad": 1.0, "direction": "left"}, **limits)
    assert path.load_factor(0.0) <= 1.1


@pytest.mark.parametrize(
    ("segment", "words"),
    [
        ({"kind": "straight", "duration_s": 5.0, "radius_m": 300.0}, "segments[0].radius_m = 300.0: a straight takes"),
        ({"kind": "straight"}, "segments[0].duration_s = None: a straight takes exactly one of duration_s, length_m"),
        (
            {"kind": "turn", "radius_m": 300.0, "bank_rad": 0.2, "angle_rad": 1.0, "direction": "left"},
            "segments[0].bank_rad = 0.2: a turn takes exactly one of radius_m, bank_rad",
        ),
        ({"kind": "turn", "radius_m": 300.0, "angle_rad": 1.0}, "segments[0].direction = None: a turn needs"),
        ({"kind": "turn", "radius_m": 300.0, "direction": "left"}, "segments[0].angle_rad = None: a turn needs"),
        ({"kind": "orbit", "radius_m": 300.0, "direction": "left", "circles": 0}, "segments[0].circles = 0: must be"),
        ({"kind": "straight", "duration_s": -1.0}, "segments[0].duration_s = -1.0: must be > 0"),
        ({"kind": "straight", "duration_s": 5.0, "climb_rate_mps": 7.0}, "segments[0].climb_rate_mps = 7.0: |h'|"),
        ({"kind": "straight", "duration_s": 2.0, "speed_mps": 40.0}, "segments[0].speed_mps = 40.0: changes the speed"),
        ({"kind": "straight", "duration_s": 5.0, "speed_mps": 60.0}, "segments[0].speed_mps = 60.0: must be in"),
        ({"kind": "turn", "radius_m": 300.0, "angle_rad": 1.0, "speed_mps": 33.0, "direction": "left"}, "speed_mps"),
        ({"kind": "straight", "duration_s": 5.0, "curve": 1}, "segments[0].curve = 1: unknown field of SegmentSpec"),
        ({"kind": "spiral"}, "segments[0].kind = 'spiral': must be one of"),
        (
            {"kind": "waypoints", "radius_m": 150.0, "waypoints_m": [[100.0, 300.0]]},
            "segments[0].waypoints_m[0] = [100.0, 300.0]: must lie ahead on the course",
        ),
        (
            {"kind": "waypoints", "radius_m": 150.0, "waypoints_m": [[100.0, 0.0], [100.0, 100.0]]},
            "segments[0].waypoints_m[0] = [100.0, 0.0]: too close to its neighbours for fillets of 150 m",
        ),
    ],
)
def test_a_path_the_airframe_cannot_fly_is_refused_in_one_line_naming_the_field(segment, words):
    with pytest.raises(ConfigError) as exc:
        build_leader_path({"segments": [segment]}, source="s.yaml")
    text = str(exc.value)
    assert text.startswith("s.yaml: leader.path.") and words in text and "\n" not in text


def test_a_segment_too_short_for_its_transitions_is_refused():
    with pytest.raises(ConfigError, match=r"segments\[1\]\.duration_s = 0\.5: too short .* needs at least"):
        _path(
            {"kind": "turn", "radius_m": 200.0, "angle_rad": 1.0, "direction": "left"},
            {"kind": "straight", "duration_s": 0.5},
            {"kind": "turn", "radius_m": 200.0, "angle_rad": 1.0, "direction": "right"},
        )


# --------------------------------------------------------------------------------------------------------------
# YAML
# --------------------------------------------------------------------------------------------------------------


def test_the_path_loads_from_yaml_and_round_trips_through_plain_data():
    text = """
initial_position_m: [10, 0, 100]
speed_mps: 30
segments:
  - {kind: straight, duration_s: 10}
  - {kind: turn, radius_m: 250, angle_rad: 1.5708, direction: right, climb_rate_mps: 1.0}
  - {kind: waypoints, radius_m: 200, waypoints_m: [[560, -1000], [1500, -1000]]}
"""
    path = build_leader_path(yaml.safe_load(text))
    spec = path.spec
    assert build(LeaderPathSpec, to_plain(spec)) == spec
    assert spec.segments[1].direction == "right" and spec.limits == PathLimits()
    assert np.allclose(path.position(0.0), [10.0, 0.0, 100.0])
    assert path.segment_index(np.array([0.0, 12.0, path.duration_s])).tolist() == [0, 1, 2]
    t = np.linspace(0.0, path.duration_s, 51)
    assert np.array_equal(LeaderPath(spec).position(t), path.position(t))  # the spec alone makes the same path


def test_times_outside_the_path_and_its_hold_are_refused():
    path = _path({"kind": "straight", "duration_s": 10.0})
    assert np.allclose(path.position(10.0 + 100.0), [110.0 * 30.0, 0.0, 0.0])
    for bad in (-1.0, 10.0 + 3600.0 + 1.0, math.nan):
        with pytest.raises(ValueError, match="t must lie in"):
            path.position(np.array([bad]))


# --------------------------------------------------------------------------------------------------------------
# any path: either refused in one line, or continuous with its bank rate bounded and its course exact
# --------------------------------------------------------------------------------------------------------------

_SEGMENTS = st.one_of(
    st.fixed_dictionaries(
        {"kind": st.just("straight"), "duration_s": st.floats(0.5, 30.0)},
        optional={"speed_mps": st.floats(20.0, 44.0), "climb_rate_mps": st.floats(-4.0, 4.0)},
    ),
    st.fixed_dictionaries(
        {
            "kind": st.just("turn"),
            "radius_m": st.floats(100.0, 800.0),
            "angle_rad": st.floats(0.05, 7.0),
            "direction": st.sampled_from(["left", "right"]),
        },
        optional={"climb_rate_mps": st.floats(-4.0, 4.0)},
    ),
    st.fixed_dictionaries(
        {
            "kind": st.just("orbit"),
            "bank_rad": st.floats(0.05, 0.7),
            "circles": st.integers(1, 2),
            "direction": st.sampled_from(["left", "right"]),
        }
    ),
)


@settings(max_examples=60, deadline=None)
@given(st.lists(_SEGMENTS, min_size=1, max_size=5))
def test_any_path_is_refused_in_one_line_or_flies_continuously_within_its_bank_rate(segments):
    try:
        path = _path(*segments)
    except ConfigError as exc:
        assert str(exc).startswith("leader.path.") and "\n" not in str(exc)
        return
    limits = PathLimits()
    nominal = sum(
        (1.0 if s["direction"] == "left" else -1.0) * (s.get("angle_rad") or 2.0 * math.pi * s.get("circles", 0))
        for s in segments
        if s["kind"] != "straight"
    )
    assert path.course(path.duration_s) == pytest.approx(nominal, abs=1e-9)
    grid = np.arange(0.0, path.duration_s, 2e-3)
    assert np.max(np.abs(np.diff(path.bank(grid)))) <= limits.max_bank_rate_rad_s * 2e-3 * (1.0 + 1e-9)
    assert np.max(np.abs(path.bank(grid))) <= limits.max_bank_rad * (1.0 + 1e-12)
    assert np.max(path.load_factor(grid)) <= limits.max_load_factor * (1.0 + 1e-12)
    instants = np.concatenate([path.knots(), path.joins()])
    instants = instants[instants > 1e-6]
    bounds = path.derivative_bounds()
    jump = np.linalg.norm(path.velocity(instants + 1e-6) - path.velocity(instants - 1e-6), axis=1)
    assert np.all(jump <= bounds.acceleration_mps2 * 2e-6 * (1.0 + 1e-6) + 1e-12)
    assert np.max(np.linalg.norm(path.acceleration(grid), axis=1)) <= bounds.acceleration_mps2 * (1.0 + 1e-12)


def test_the_example_of_docs_three_d_loads_and_ends_on_its_last_waypoint():
    text = (Path(__file__).resolve().parents[4] / "docs" / "three-d.md").read_text(encoding="utf-8")
    block = yaml.safe_load(text.split("```yaml\n", 1)[1].split("```", 1)[0])["path"]
    path = build_leader_path(block)
    last = block["segments"][-1]["waypoints_m"][-1]
    assert np.allclose(path.position(path.duration_s)[:2], last, atol=1e-9)
