"""The defaults derived from the airframe and the formation (testbed/plan/derived_defaults.py), against their
formulas."""

import dataclasses
import math

import numpy as np
import pytest

from controller.assignment import assign
from controller.errors import ConfigError
from controller.observer import DistributedLeaderObserver, ObserverEstimate
from fdm_bridge import environment_at, load_airframe
from testbed.analysis.metrics import region_excess
from testbed.plan.derived_defaults import AUTHORITY_MARGIN, authority, elevator_bandwidth, speed_command_band
from testbed.plan.flight_plan import plan_flight
from testbed.plan.formation import plan_formation, start_margin
from testbed.plan.nominal import nominal_airframe
from testbed.scenario.loading import load_scenario
from testbed.scenario.spec import LeaderSpec
from testbed.studies.formation_set import formation_set


def planned_scenario(source, **options):
    """The scenario as it flies: loaded (:func:`load_scenario`), then planned (:func:`plan_flight`)."""
    return plan_flight(load_scenario(source, **options), str(source) if not isinstance(source, dict) else "").scenario


PAPER = "scenarios/paper_diamond.yaml"


def _drag_per_mass(nom, V, gamma):
    # D/m = 0.5 rho V^2 S (CD_p + k CL^2) / m with CL from lift = weight cos(gamma), written out independently
    q = 0.5 * nom.density_kg_m3 * V * V
    cl = nom.mass_kg * nom.gravity_mps2 * math.cos(gamma) / (q * nom.wing_area_m2)
    return q * nom.wing_area_m2 * (nom.CD_p + nom.k_induced * cl * cl) / nom.mass_kg


def test_the_paper_scenario_keeps_its_defaults():
    sc = planned_scenario(PAPER)
    assert sc.controller.position.max_relative_speed == 3.0
    assert sc.controller.performance == dataclasses.replace(sc.controller.performance, kappa=0.2, varpi_inf=0.05)
    assert sc.controller.path_timing.mode == "free"
    assert sc.controller.performance.varpi_0 == 0.5
    assert sc.controller.speed_command_limits == (22.0, 38.0)
    assert sc.controller.flight_path.elevator.k38 == 20.0
    # the leader's 0.02 m/s^2 is vertical: along the paths at most 0.003 m/s^2, x (0.1 s)^2 < 3e-5 m
    margin = start_margin(sc, plan_formation(sc).starts, plan_formation(sc).slot_offsets)
    assert np.all((margin >= 0.0) & (margin < 3e-5))
    assert plan_flight(sc).scenario == sc  # idempotent


def test_descent_lowers_the_cap_to_the_braking_authority():
    sc = plan_flight({s.name: s for s in formation_set()}["descending"]).scenario
    nom = nominal_airframe(load_airframe(), environment_at(sc.origin_altitude_m))
    # worst point: the descent plus the paper's 0.1 sin(0.2 t) at its lowest, -2.1 m/s; the 1001 samples over
    # 60 s find that minimum within (0.2 * 0.03)^2 / 2 = 2e-5 of 0.1 m/s, far inside rel = 1e-4 on the braking
    gamma = math.atan2(-2.1, 30.0)
    brake = _drag_per_mass(nom, math.hypot(30.0, 2.1), gamma) + nom.gravity_mps2 * math.sin(gamma)
    auth = authority(sc, nom, 120.0)
    assert auth.brake_mps2 == pytest.approx(brake, rel=1e-4)
    assert sc.controller.position.max_relative_speed == pytest.approx(AUTHORITY_MARGIN * auth.brake_mps2 / 0.3)
    assert sc.controller.position.max_relative_speed < 1.3  # against 3 m/s level


def test_a_slower_start_moves_its_path_start_back_by_the_speed_loop_drift():
    sc = planned_scenario(PAPER)
    slow = dataclasses.replace(sc.followers[0], airspeed_mps=28.0)
    sc2 = dataclasses.replace(sc, followers=(slow, *sc.followers[1:]))
    f = plan_formation(sc)
    margin = start_margin(sc2, f.starts, f.slot_offsets)
    u = (f.slot_offsets[0] - f.starts[0]) / np.linalg.norm(f.slot_offsets[0] - f.starts[0])
    # the leader's acceleration at t = 0, 0.1 x 0.2 m/s^2 upwards, over the engine lag 0.1 s squared
    accel = max(0.0, float(u @ np.array([0.0, 0.1 * 0.2]))) * 0.1**2
    expected = max(0.0, -float(u @ np.array([-2.0, 0.0]))) / sc.controller.velocity.k21 + accel
    assert margin[0] == pytest.approx(expected, rel=1e-12)
    assert np.all(margin[1:] < 3e-5)


def test_lanes_fly_synchronised_with_capt_order():
    sc = plan_flight({s.name: s for s in formation_set()}["column_six"]).scenario
    f = plan_formation(sc)
    assert f.synchronised and sc.controller.path_timing.mode == "synchronised"
    starts = np.array([fl.position_m for fl in sc.followers]) - np.asarray(sc.leader.initial_position_m)
    slots = np.array([fl.slot_m for fl in sc.followers])
    np.testing.assert_array_equal(f.slot_numbers - 1, assign(starts, slots, method="capt"))
    # the column keeps its order: the front start takes the front slot
    assert f.slot_offsets[np.argmax(f.starts[:, 0]), 0] == slots[:, 0].max()
    T = sc.controller.path_timing.duration_s
    b_max = float(np.linalg.norm(f.b, axis=1).max())
    assert math.pi * b_max / (2 * T) <= sc.controller.position.max_relative_speed * (1 + 1e-12)
    np.testing.assert_allclose(f.c, sc.avoidance_fraction * f.sync_clearance)


def test_baselines_never_fly_synchronised():
    sc = {s.name: s for s in formation_set()}["column_six"]
    sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, position_law="backstepping"))
    assert plan_formation(sc).synchronised is False


def test_synchronised_region_is_the_disc_about_the_target():
    # target = slot + (1 - s) b; c = 0.5; a point 0.3 m beside the half-way target is inside, 0.8 m is 0.3 outside
    b = (-10.0, 0.0)
    for offset, expected in ((0.3, 0.0), (0.8, 0.3)):
        e = (-5.0, offset)
        got = region_excess(e[0], e[1], b[0], b[1], 0.5, 0.5)
        assert float(got) == pytest.approx(expected, abs=1e-12)
    # NaN progress: the paper's region (the same point 0.8 m beside the path is 0.3 m outside its strip too,
    # and at 5 m along the path the half-way point 0 m beside it is inside)
    assert float(region_excess(-5.0, 0.0, b[0], b[1], 0.5, np.nan)) == 0.0


def test_a_manoeuvring_leader_raises_the_envelope_floor():
    sc = plan_flight({s.name: s for s in formation_set()}["manoeuvre"]).scenario
    a_bar = LeaderSpec(sine_amplitude_mps=(0.0, 1.0), sine_omega_rad_s=0.5).acceleration_bound_mps2
    # the observer's error, independently: the Python observer loop along the leader at the control rate
    dt = 1.0 / sc.plant_rates().control_rate_hz
    leader = sc.leader
    n = sc.n
    start = ObserverEstimate(np.tile(leader.position(0.0), (n, 1)), np.tile(leader.velocity(0.0), (n, 1)))
    obs = DistributedLeaderObserver(sc.communication_graph(), sc.controller.observer, start)
    err = np.zeros(n)
    for k in range(int(round(sc.duration_s / dt))):
        est = obs.step(leader.position(k * dt), leader.velocity(k * dt), dt)
        err = np.maximum(err, np.linalg.norm(est.position - leader.position((k + 1) * dt), axis=1))
    assert 1e-3 < err.max() < 1e-2  # a sign gain below a_bar: millimetres, not zero
    c = plan_formation(sc).c
    expected = min(0.4, float(np.max((0.4 * a_bar + 2.0 * err) / c)))
    assert sc.controller.performance.varpi_inf == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize(
    ("speed", "band", "k38"),
    [
        (30.0, (22.0, 38.0), 20.0),  # Table 1's values
        (22.0, (18.0, 38.0), 20.0),  # floor: 1.2 x the envelope's 15 m/s
        (38.0, (22.0, 46.0), 20.0 * (38.0 / 30.0) ** 3),
        (45.0, (22.0, 47.0), 20.0 * 1.5**3),  # ceiling: 50 - 0.2 x 15 m/s
    ],
)
def test_speed_commands_and_elevator_bandwidth_follow_the_leader_speed(speed, band, k38):
    sc = {s.name: s for s in formation_set()}["vee_five_shifted"]
    followers = tuple(dataclasses.replace(f, airspeed_mps=speed) for f in sc.followers)
    leader = dataclasses.replace(sc.leader, velocity_mps=(speed, 0.0), sine_amplitude_mps=(0.0, 0.0))
    sc = dataclasses.replace(sc, leader=leader, followers=followers)
    resolved = plan_flight(sc).scenario
    assert speed_command_band(sc) == band == resolved.controller.speed_command_limits
    assert resolved.controller.flight_path.elevator.k38 == pytest.approx(k38, rel=1e-12)
    assert plan_flight(resolved).scenario == resolved  # idempotent
    off = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, derived_bounds=False))
    assert speed_command_band(off) == (22.0, 38.0) and elevator_bandwidth(off) == 20.0


def test_a_start_velocity_across_its_path_raises_varpi_0():
    sc = {s.name: s for s in formation_set()}["mixed_states"]
    f = plan_formation(sc)
    v_l = sc.leader.velocity(0.0)
    drift = []
    for i, spec in enumerate(sc.followers):  # |velocity across the path| / min(k21, k31) = 1 1/s, written out
        d = f.slot_offsets[i] - f.starts[i]
        normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
        v = spec.airspeed_mps * np.array([math.cos(spec.gamma_rad), math.sin(spec.gamma_rad)]) - v_l
        drift.append(abs(float(normal @ v)))
    expected = min(0.9, max(0.5, float(np.max(np.array(drift) / f.c))))
    assert plan_flight(sc).scenario.controller.performance.varpi_0 == pytest.approx(expected, rel=1e-12)


def test_a_start_on_its_slot_is_refused_with_the_follower_named():
    data = {
        "name": "near",
        "followers": [
            {"position_m": [12.0, -5.0], "slot_m": [2.5, -5.0]},
            {"position_m": [12.55, 5.0], "slot_m": [2.5, 5.0]},  # 0.05 m from its slot (leader at [10, 0])
            {"position_m": [-2.0, 0.0], "slot_m": [-2.5, 0.0]},
        ],
    }
    with pytest.raises(ConfigError) as exc:
        planned_scenario(data)
    message = str(exc.value)
    assert "followers[1].position_m" in message and "0.05 m from its slot 2" in message and "0.1 m" in message
    data["followers"][1]["position_m"] = [12.7, 5.0]  # 0.2 m: eq. (20) holds with c = 0.9 ||b||
    sc = planned_scenario(data)
    assert plan_formation(sc).c[1] == pytest.approx(0.9 * 0.2, rel=1e-9)


def test_random_formations_are_fixed_valid_and_distinct():
    from testbed.scenario.validation import validate
    from testbed.studies.formation_set import random_formation

    for mixing in ("light", "heavy"):
        drawn = [random_formation(k, mixing) for k in range(12)]
        for s in drawn:
            validate(s, s.name)
        assert drawn[5] == random_formation(5, mixing)  # the same formation on every call
        assert len({s.followers for s in drawn}) == 12
    heavy = random_formation(0, "heavy")
    speeds = [f.airspeed_mps for f in heavy.followers]
    assert max(speeds) - min(speeds) > 0.5  # heavy mixing always spreads the starts
