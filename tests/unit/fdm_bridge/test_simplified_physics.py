"""The simplified plant (eqs. 2-7) against physics, with an airframe parsed from the XML (no JSBSim)."""

import numpy as np
import pytest

from fdm_bridge import trim_simplified
from fdm_bridge.aero import LINEAR_LIFT, airframe_record, longitudinal_forces
from fdm_bridge.conventions import NOSE_UP_ELEVATOR_SIGN
from fdm_bridge.options import PlantRates, RealismOptions
from fdm_bridge.plant import InitialConditions
from fdm_bridge.simplified import SimplifiedPlant

RATES = PlantRates(100.0, 200.0)


def plant(xml_airframe, env, realism=RealismOptions.off(), n=1):
    return SimplifiedPlant(n, env.altitude_m, RATES, realism, airframe=xml_airframe, environment=env)


@pytest.mark.parametrize("V, gamma", [(25.0, 0.0), (30.0, 0.0), (35.0, 0.0), (30.0, np.radians(3))])
def test_trim_balances_forces_and_moment(xml_airframe, isa_300m, V, gamma):
    """Residuals of the force balance, recomputed here from L, D, M (tolerance: 1e-9 N, 1e-9 N m)."""
    t = trim_simplified(V, gamma, 300.0, airframe=xml_airframe, environment=isa_300m)
    L, D, M = longitudinal_forces(
        V, t.alpha_rad, 0.0, t.elevator_rad, isa_300m.density_kg_m3, airframe_record(xml_airframe), LINEAR_LIFT
    )
    W = xml_airframe.mass_kg * isa_300m.gravity_mps2
    along = t.thrust_n * np.cos(t.alpha_rad) - D - W * np.sin(gamma)
    normal = L + t.thrust_n * np.sin(t.alpha_rad) - W * np.cos(gamma)
    print(f"V={V} gamma={gamma:.4f}: along {along:.2e} N, normal {normal:.2e} N, moment {M:.2e} N m")
    assert abs(along) < 1e-9 and abs(normal) < 1e-9 and abs(M) < 1e-9


def test_trim_holds_when_flown(xml_airframe, isa_300m):
    """Held trim inputs keep V and gamma within 1e-9 over 10 s (RK4 of an equilibrium)."""
    p = plant(xml_airframe, isa_300m)
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]))
    for _ in range(1000):
        s = p.step(start.thrust_n, start.elevator_rad)
    assert abs(s.V[0] - 30.0) < 1e-9 and abs(s.gamma[0]) < 1e-9
    assert s.x[0] == pytest.approx(300.0, rel=1e-12)


def test_climb_gains_altitude_at_V_sin_gamma(xml_airframe, isa_300m):
    """A trimmed 3 deg climb: z(10 s) = 10 V sin(gamma) within 1e-9 relative (an exact equilibrium)."""
    g = np.radians(3.0)
    p = plant(xml_airframe, isa_300m)
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[g]))
    for _ in range(1000):
        s = p.step(start.thrust_n, start.elevator_rad)
    assert s.z[0] == pytest.approx(10.0 * 30.0 * np.sin(g), rel=1e-9)


def test_nose_up_command_raises_q(xml_airframe, isa_300m):
    """A nose-up elevator step (sign NOSE_UP_ELEVATOR_SIGN) from trim makes q positive."""
    p = plant(xml_airframe, isa_300m)
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]))
    s = p.step(start.thrust_n, start.elevator_rad + NOSE_UP_ELEVATOR_SIGN * 0.02)
    assert s.q[0] > 0.0


def test_servo_lags_and_rate_limits(xml_airframe, isa_300m):
    """Elevator step of 0.5 rad: slope capped at 6 rad/s, then the 0.05 s exponential.

    The rate limit binds while |error|/tau > 6, i.e. for error > 0.3 rad: the first
    0.2 rad take 0.2/6 = 33.3 ms; afterwards error = 0.3 exp(-(t - t1)/tau).
    Tolerance 1e-3 rad: RK4 at 200 Hz across the kink of the rate limit.
    """
    r = RealismOptions(servo=True, thrust_lag=False, stall=False)
    p = plant(xml_airframe, isa_300m, r)
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]))
    e0 = start.elevator_rad[0]
    cmd = e0 + 0.5
    t, de = [], []
    for _ in range(20):
        s = p.step(start.thrust_n, [cmd])
        t.append(s.t_s)
        de.append(s.elevator_rad[0] - e0)
    t, de = np.array(t), np.array(de)
    t1 = 0.2 / 6.0
    expected = np.where(t < t1, 6.0 * t, 0.5 - 0.3 * np.exp(-(t - t1) / 0.05))
    np.testing.assert_allclose(de, expected, atol=1e-3)


@pytest.mark.parametrize("rate_limit", [6.0, 2.0])
def test_servo_rate_limit_holds(xml_airframe, isa_300m, rate_limit):
    """Full-deflection square-wave commands: over every control period the elevator moves at most
    rate_limit * dt, and reaches that bound while far from the command.

    Each RK4 stage's slope is clipped to +-rate_limit, so their weighted mean is too: the bound
    holds to rounding (1e-12 relative); it is reached within 1e-9 relative while
    |error| / tau > rate_limit.
    """
    r = RealismOptions(servo=True, thrust_lag=False, stall=False, servo_rate_limit_rad_s=rate_limit)
    p = plant(xml_airframe, isa_300m, r)
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]))
    limit = xml_airframe.elevator_limit_rad
    elevator = [start.elevator_rad[0]]
    for k in range(60):
        command = limit if (k // 15) % 2 == 0 else -limit
        elevator.append(p.step(start.thrust_n, [command]).elevator_rad[0])
    moves = np.abs(np.diff(elevator))
    bound = rate_limit * RATES.control_dt_s
    assert moves.max() <= bound * (1.0 + 1e-12)
    assert moves.max() >= bound * (1.0 - 1e-9)
    assert np.all(np.abs(elevator) <= limit)


def test_thrust_lag_is_first_order(xml_airframe, isa_300m):
    """Thrust step of 10 N: T - T0 = 10 (1 - exp(-t/0.1)) within 1e-6 N (RK4 of a linear ODE, h = 5 ms)."""
    r = RealismOptions(servo=False, thrust_lag=True, stall=False)
    p = plant(xml_airframe, isa_300m, r)
    start = p.reset(InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0]))
    for _ in range(1, 51):
        s = p.step(start.thrust_n + 10.0, start.elevator_rad)
        assert s.thrust_n[0] - start.thrust_n[0] == pytest.approx(10 * (1 - np.exp(-s.t_s / 0.1)), abs=1e-6)


def test_followers_are_independent(xml_airframe, isa_300m):
    """Vectorised over followers: a command on follower 1 does not move follower 0 (bit-identical)."""
    ic = InitialConditions(x=[0.0, -5.0], z=[0.0, 3.0], V=[30.0, 28.0], gamma=[0.0, 0.0])
    a, b = plant(xml_airframe, isa_300m, n=2), plant(xml_airframe, isa_300m, n=2)
    sa, sb = a.reset(ic), b.reset(ic)
    for _ in range(50):
        xa = a.step(sa.thrust_n, sa.elevator_rad)
        xb = b.step(sb.thrust_n + np.array([0.0, 20.0]), sb.elevator_rad)
    assert xa.V[0] == xb.V[0] and xa.z[0] == xb.z[0]
    assert xa.V[1] != xb.V[1]
