"""JSBSim flying open loop: frame, sign convention, realism features, and agreement with the simplified plant."""

import numpy as np
import pytest

from fdm_bridge import InitialConditions, PlantRates, RealismOptions, make_plant
from fdm_bridge import properties as P
from fdm_bridge.conventions import NOSE_UP_ELEVATOR_SIGN
from fdm_bridge.jsbsim_plant import JSBSimPlant
from testbed.studies.plant_response import ResponseSpec, compare_plants, fly_response

RATES = PlantRates(100.0, 200.0)


def fly_held(plant, ic, seconds, d_thrust=0.0, d_elevator=0.0):
    start = plant.reset(ic)
    states = [plant.state()]
    for _ in range(int(seconds * RATES.control_rate_hz)):
        states.append(plant.step(start.thrust_n + d_thrust, start.elevator_rad + d_elevator))
    return start, states


def test_climb_gains_altitude_at_V_sin_gamma():
    """Trimmed 3 deg climb on JSBSim: z(5 s) - z(0) = integral of V sin(gamma) dt within 1 %,
    and within 1 % of 5 V0 sin(gamma0); x advances by the integral of V cos(gamma) within 1 %."""
    g0 = np.radians(3.0)
    p = make_plant("jsbsim", 1, 300.0, RATES)
    _, states = fly_held(p, InitialConditions(x=[-7.0], z=[2.0], V=[30.0], gamma=[g0]), 5.0)
    t = np.array([s.t_s for s in states])
    V, gamma = np.array([s.V[0] for s in states]), np.array([s.gamma[0] for s in states])
    dz = states[-1].z[0] - states[0].z[0]
    dx = states[-1].x[0] - states[0].x[0]
    assert states[0].x[0] == pytest.approx(-7.0, abs=1e-9) and states[0].z[0] == pytest.approx(2.0, abs=1e-6)
    assert dz == pytest.approx(np.trapezoid(V * np.sin(gamma), t), rel=0.01)
    assert dz == pytest.approx(5.0 * 30.0 * np.sin(g0), rel=0.01)
    assert dx == pytest.approx(np.trapezoid(V * np.cos(gamma), t), rel=0.01)


def test_followers_share_the_scenario_origin():
    """Two followers with different starts keep their x and z offsets in the shared frame (1 mm)."""
    p = make_plant("jsbsim", 2, 300.0, RATES)
    _, states = fly_held(p, InitialConditions(x=[0.0, -12.0], z=[0.0, 5.0], V=[30.0, 30.0], gamma=[0.0, 0.0]), 2.0)
    s = states[-1]
    assert s.x[0] - s.x[1] == pytest.approx(12.0, abs=1e-3)
    assert s.z[1] - s.z[0] == pytest.approx(5.0, abs=1e-3)


@pytest.mark.parametrize("kind", ["jsbsim", "simplified"])
def test_nose_up_command_raises_q(kind):
    """The convention of fdm_bridge.conventions on both plants: nose-up elevator -> q > 0."""
    p = make_plant(kind, 1, 300.0, RATES)
    _, states = fly_held(
        p, InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]), 0.2, d_elevator=NOSE_UP_ELEVATOR_SIGN * 0.05
    )
    assert states[-1].q[0] > 0.01


def test_doublet_plants_agree_and_the_difference_is_integration_error():
    """Elevator doublet 0.05 rad at 30 m/s, realism off, 10 s.

    JSBSim integrates with multistep (Adams-Bashforth) schemes, the simplified plant with
    RK4; at each input discontinuity a multistep method is first-order accurate.  So the
    differences must (a) stay small against the response (q peaks at about 0.47 rad/s,
    alpha moves by 0.15 rad): RMS below 2 % and max below 5 % of those swings, and (b) halve
    when the FDM step halves (ratio in [0.4, 0.6]), which shows they are integration error and
    not a model mismatch.
    """
    diffs = {}
    for fdm_rate in (200.0, 400.0):
        spec = ResponseSpec(input="doublet", amplitude=0.05, rates=PlantRates(100.0, fdm_rate))
        log = __import__("pandas").concat(
            [fly_response(spec, k, RealismOptions.off()) for k in ("jsbsim", "simplified")]
        )
        diffs[fdm_rate] = compare_plants(log)
    d = diffs[200.0]
    print({k: (f"{v['rms']:.2e}", f"{v['max_abs']:.2e}") for k, v in d.items()})
    swings = {"q": 0.47, "alpha": 0.15, "gamma": 0.1, "V": 0.8}
    for state, swing in swings.items():
        assert d[state]["rms"] < 0.02 * swing, state
        assert d[state]["max_abs"] < 0.05 * swing, state
    for state in ("q", "alpha", "gamma"):
        ratio = diffs[400.0][state]["max_abs"] / d[state]["max_abs"]
        assert 0.4 < ratio < 0.6, (state, ratio)


def test_doublet_stays_in_the_vertical_plane():
    """Realism on: JSBSim's roll and sideslip stay below 0.5 deg through a 0.05 rad doublet."""
    p = JSBSimPlant(1, 300.0, RATES, RealismOptions())
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]))
    s = p.followers[0].session
    worst_phi = worst_beta = 0.0
    for k in range(1000):
        t = k * RATES.control_dt_s
        d = 0.05 if 1.0 <= t < 1.5 else (-0.05 if 1.5 <= t < 2.0 else 0.0)
        p.step(start.thrust_n, start.elevator_rad + d)
        worst_phi = max(worst_phi, abs(s.get(P.PHI_RAD)))
        worst_beta = max(worst_beta, abs(s.get(P.BETA_RAD)))
    print(f"max |phi| {np.degrees(worst_phi):.2e} deg, max |beta| {np.degrees(worst_beta):.2e} deg")
    assert np.degrees(worst_phi) < 0.5 and np.degrees(worst_beta) < 0.5


def test_jsbsim_servo_delays_and_rate_limits():
    """JSBSim's servo: an elevator step of 0.5 rad moves at 6 rad/s, then as a 0.05 s lag.

    Same closed form as the simplified plant's test.  The XML updates the servo exactly per
    FDM step (lag) with the travel capped at rate_limit * h, so only the step holding the
    kink between the two regimes deviates: tolerance 1e-3 rad (< 6 rad/s * 5 ms / 30).
    """
    p = JSBSimPlant(1, 300.0, RATES, RealismOptions(servo=True, thrust_lag=False, stall=False))
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]))
    e0 = start.elevator_rad[0]
    t, de = [], []
    for _ in range(20):
        s = p.step(start.thrust_n, [e0 + 0.5])
        t.append(s.t_s)
        de.append(s.elevator_rad[0] - e0)
    t, de = np.array(t), np.array(de)
    t1 = 0.2 / 6.0
    expected = np.where(t < t1, 6.0 * t, 0.5 - 0.3 * np.exp(-(t - t1) / 0.05))
    np.testing.assert_allclose(de, expected, atol=1e-3)
    assert np.max(np.diff(de) / RATES.control_dt_s) <= 6.0 + 1e-9


def test_jsbsim_thrust_lags():
    """JSBSim's thrust lag: a 10 N step follows 10 (1 - exp(-t/0.1)) within 1e-9 N.

    The XML applies the exact solution of the lag over each FDM step for a held command."""
    p = JSBSimPlant(1, 300.0, RATES, RealismOptions(servo=False, thrust_lag=True, stall=False))
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]))
    for _ in range(50):
        s = p.step(start.thrust_n + 10.0, start.elevator_rad)
        assert s.thrust_n[0] - start.thrust_n[0] == pytest.approx(10 * (1 - np.exp(-s.t_s / 0.1)), abs=1e-9)


def test_realism_off_acts_immediately():
    """All realism off: the elevator and thrust acting equal the commands at once (the paper's model)."""
    p = JSBSimPlant(1, 300.0, RATES, RealismOptions.off())
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]))
    s = p.step(start.thrust_n + 5.0, start.elevator_rad + 0.1)
    assert s.elevator_rad[0] == pytest.approx(start.elevator_rad[0] + 0.1, abs=1e-12)
    assert s.thrust_n[0] == pytest.approx(start.thrust_n[0] + 5.0, abs=1e-9)


def test_reset_after_a_flight_starts_trimmed_again():
    """A second reset on the same instances starts at rest in trim (actuators at the trim values)."""
    p = JSBSimPlant(1, 300.0, RATES, RealismOptions())
    ic = InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0])
    fly_held(p, ic, 1.0, d_elevator=0.2, d_thrust=30.0)
    start, states = fly_held(p, ic, 1.0)
    assert states[0].elevator_rad[0] == pytest.approx(start.elevator_rad[0], abs=1e-12)
    assert states[0].thrust_n[0] == pytest.approx(start.thrust_n[0], abs=1e-9)
    assert abs(states[-1].V[0] - 30.0) < 1e-3 and abs(states[-1].gamma[0]) < 1e-3
