"""The simplified plant in wind: the derivatives against eqs. (2w)-(5w) written out, a
steady wind against the closed form, a wind ramp against an independent ODE solver, a gust that
leaves the ground velocity continuous, and the compiled step against the plant's own advance.

Airframe from the XML, ISA atmosphere (conftest fixtures): no JSBSim.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controller.errors import ConfigError
from fdm_bridge.options import PlantRates, RealismOptions
from fdm_bridge.plant import STATE_FIELDS, WIND_FIELDS, InitialConditions
from fdm_bridge.simplified import SimplifiedPlant
from fdm_bridge.simplified_kernel import (
    FollowerState,
    WindSample,
    advance_period,
    derivatives,
    derivatives_in_wind,
    simplified_record,
)

RATES = PlantRates(100.0, 200.0)
STARTS = InitialConditions(x=[-8.0, -10.0, -12.0], z=[-8.0, 4.0, 3.0], V=[30.0, 26.0, 33.0], gamma=[0.0, 0.05, -0.05])
N = STARTS.n
X, Z, V, GAMMA, ALPHA, Q = (STATE_FIELDS.index(name) for name in ("x", "z", "V", "gamma", "alpha", "q"))


def _plant(xml_airframe, isa_300m, realism=RealismOptions.off(), wind=True) -> SimplifiedPlant:
    plant = SimplifiedPlant(N, 300.0, RATES, realism, airframe=xml_airframe, environment=isa_300m)
    if wind:
        plant.enable_wind()
    return plant


def _wind(wx, wz, wx_rate=0.0, wz_rate=0.0, q_gust=0.0) -> np.ndarray:
    """(5, N) the same wind at every follower."""
    values = np.array([wx, wz, wx_rate, wz_rate, q_gust], dtype=float)
    return np.broadcast_to(values[:, None], (len(WIND_FIELDS), N)).copy()


def _random_state(rng) -> FollowerState:
    return FollowerState(
        x=rng.normal() * 10,
        z=rng.normal() * 5,
        V=rng.uniform(15.0, 45.0),
        gamma=rng.uniform(-0.5, 0.5),
        alpha=rng.uniform(-0.4, 0.4),
        q=rng.normal(),
        thrust=rng.uniform(0.0, 120.0),
        elevator=rng.uniform(-0.8, 0.8),
    )


@pytest.mark.parametrize("realism", [RealismOptions.off(), RealismOptions()], ids=["off", "on"])
def test_wind_derivatives_are_eqs_2w_to_5w(xml_airframe, isa_300m, realism):
    """At random states, winds and wind rates the kernel's rates equal the still-air rates plus the
    wind terms written out here (1e-12 relative of each rate's scale: the same expressions,
    possibly reassociated); alpha_dot = q - gamma_dot with the wind's gamma_dot."""
    P = simplified_record(xml_airframe, isa_300m, realism, wind=True)
    rng = np.random.default_rng(13)
    for _ in range(200):
        s = _random_state(rng)
        w = WindSample(*rng.normal(0.0, [8.0, 3.0, 4.0, 2.0]), 0.0)
        thrust_cmd, elevator_cmd = rng.uniform(0.0, 120.0), rng.uniform(-0.5, 0.5)
        still = derivatives(s, thrust_cmd, elevator_cmd, P)
        got = derivatives_in_wind(s, thrust_cmd, elevator_cmd, P, w)
        c, sn = np.cos(s.gamma), np.sin(s.gamma)
        gamma_dot = still.gamma + (w.wx_rate * sn - w.wz_rate * c) / s.V
        expected = still._replace(
            x=s.V * c + w.wx,
            z=s.V * sn + w.wz,
            V=still.V - (w.wx_rate * c + w.wz_rate * sn),
            gamma=gamma_dot,
            alpha=s.q - gamma_dot,
        )
        for name, a, b in zip(FollowerState._fields, got, expected):
            assert a == pytest.approx(b, rel=1e-12, abs=1e-12 * max(abs(s.V), 1.0)), name


@pytest.mark.parametrize("realism", [RealismOptions.off(), RealismOptions()], ids=["off", "on"])
def test_the_rotational_gust_is_the_pitch_rate_the_aerodynamics_see(xml_airframe, isa_300m, realism):
    """A rotational gust q_g changes only what the aerodynamics see: lift and moment (hence gamma_dot, V_dot
    through drag, q_dot) are those of the pitch rate q - q_g (longitudinal_forces called here with it), while
    alpha_dot = q - gamma_dot keeps the airframe's own q and the kinematics are untouched (1e-12 relative)."""
    from fdm_bridge.aero import longitudinal_forces

    P = simplified_record(xml_airframe, isa_300m, realism, wind=True)
    af, m = P.airframe, P.airframe.mass_kg
    rng = np.random.default_rng(21)
    for _ in range(100):
        s = _random_state(rng)
        q_g = rng.normal(0.0, 0.3)
        got = derivatives_in_wind(s, 20.0, -0.05, P, WindSample(0.0, 0.0, 0.0, 0.0, q_g))
        elevator = s.elevator if P.servo else -0.05
        thrust = s.thrust if P.thrust_lag else 20.0
        lift, drag, moment = longitudinal_forces(s.V, s.alpha, s.q - q_g, elevator, P.density_kg_m3, af, P.stall)
        g = P.gravity_mps2
        gamma_dot = (lift - m * g * np.cos(s.gamma) + thrust * np.sin(s.alpha)) / (m * s.V)
        V_dot = (thrust * np.cos(s.alpha) - drag) / m - g * np.sin(s.gamma)
        for name, a, b in (("gamma", got.gamma, gamma_dot), ("V", got.V, V_dot), ("q", got.q, moment / af.iyy_kg_m2),
                           ("alpha", got.alpha, s.q - gamma_dot), ("x", got.x, s.V * np.cos(s.gamma))):  # fmt: skip
            assert a == pytest.approx(b, rel=1e-12, abs=1e-12), name


def test_zero_wind_gives_exactly_the_still_air_derivatives_and_flight(xml_airframe, isa_300m):
    """A zero wind adds exact zeros: the derivatives, and a whole flight with wind enabled and W = 0,
    equal the still-air plant's bit for bit."""
    P = simplified_record(xml_airframe, isa_300m, RealismOptions(), wind=True)
    rng = np.random.default_rng(5)
    for _ in range(100):
        s = _random_state(rng)
        calm = WindSample(0.0, 0.0, 0.0, 0.0, 0.0)
        assert derivatives_in_wind(s, 20.0, -0.05, P, calm) == derivatives(s, 20.0, -0.05, P)
    still = _plant(xml_airframe, isa_300m, RealismOptions(), wind=False)
    windy = _plant(xml_airframe, isa_300m, RealismOptions())
    windy.set_wind(_wind(0.0, 0.0))
    start = still.reset(STARTS)
    windy.reset(STARTS)
    a, b = np.empty((8, N)), np.empty((8, N))
    for k in range(200):
        thrust, elevator = start.thrust_n + 30.0 * np.sin(0.05 * k), start.elevator_rad + 0.1 * np.cos(0.1 * k)
        still.advance(thrust, elevator)
        windy.advance(thrust, elevator)
        still.read_state(a)
        windy.read_state(b)
        assert np.array_equal(a, b), f"tick {k}"


def test_a_steady_wind_moves_the_ground_track_only(xml_airframe, isa_300m):
    """Trimmed start in a steady wind, trim commands held for 5 s: the air-relative state stays at
    trim and x(t) - x(0) = (V cos gamma + Wx) t, z likewise.  Tolerances: 1e-9 on the state (the
    trim's residuals are ~1e-13 and the density is constant: the trim is an exact equilibrium of
    eqs. (2w)-(6) when W' = 0) and 1e-8 m on the track (rounding over 1000 RK4 steps of ~0.15 m)."""
    wind = (-6.0, 1.5)
    plant = _plant(xml_airframe, isa_300m)
    plant.set_wind(_wind(*wind))
    start = plant.reset(STARTS)
    y0 = np.empty((8, N))
    plant.read_state(y0)
    for _ in range(500):
        plant.advance(start.thrust_n, start.elevator_rad)
    y = np.empty((8, N))
    plant.read_state(y)
    t = plant.t_s
    np.testing.assert_allclose(y[[V, GAMMA, ALPHA, Q]], y0[[V, GAMMA, ALPHA, Q]], rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(y[X] - y0[X], (STARTS.V * np.cos(STARTS.gamma) + wind[0]) * t, rtol=0.0, atol=1e-8)
    np.testing.assert_allclose(y[Z] - y0[Z], (STARTS.V * np.sin(STARTS.gamma) + wind[1]) * t, rtol=0.0, atol=1e-8)
    out = np.empty((2, N))
    plant.read_wind(out)
    assert np.array_equal(out, np.array(wind)[:, None] * np.ones(N))


def test_a_wind_ramp_matches_an_independent_ode_solver(xml_airframe, isa_300m):
    """A wind ramp W(t) = W0 + W' t given once (the plant continues the hold from period to period)
    against solve_ivp (DOP853, rtol 1e-11) on eqs. (2w)-(6) written out here: agreement to 1e-7
    after 3 s, RK4's error at h = 5 ms (test_simplified_kernel measures < 1e-7 in still air); an
    RK4 that took the wind at the step's start for every stage would be off by ~1e-4."""
    af, env = xml_airframe, isa_300m
    P = simplified_record(af, env, RealismOptions.off(), wind=True)
    w0, rate = np.array([2.0, -0.5]), np.array([-1.5, 0.4])
    plant = _plant(af, env)
    plant.set_wind(_wind(*w0, *rate))
    start = plant.reset(STARTS)
    for _ in range(300):
        plant.advance(start.thrust_n, start.elevator_rad)
    y = np.empty((8, N))
    plant.read_state(y)
    out = np.empty((2, N))
    plant.read_wind(out)
    np.testing.assert_allclose(out, (w0 + rate * plant.t_s)[:, None] * np.ones(N), rtol=0.0, atol=1e-12)
    from fdm_bridge.aero import longitudinal_forces

    m, g = af.mass_kg, env.gravity_mps2
    for i in range(N):
        thrust, elevator = start.thrust_n[i], start.elevator_rad[i]

        def rhs(t, s, thrust=thrust, elevator=elevator):
            _x, _z, V, gamma, alpha, q = s
            wx, wz = w0 + rate * t
            L, D, M = longitudinal_forces(V, alpha, q, elevator, env.density_kg_m3, P.airframe, P.stall)
            gamma_dot = (L - m * g * math.cos(gamma) + thrust * math.sin(alpha)) / (m * V)
            gamma_dot += (rate[0] * math.sin(gamma) - rate[1] * math.cos(gamma)) / V
            V_dot = (thrust * math.cos(alpha) - D) / m - g * math.sin(gamma)
            V_dot -= rate[0] * math.cos(gamma) + rate[1] * math.sin(gamma)
            return [
                V * math.cos(gamma) + wx,
                V * math.sin(gamma) + wz,
                V_dot,
                gamma_dot,
                q - gamma_dot,
                M / af.iyy_kg_m2,
            ]

        s0 = [STARTS.x[i], STARTS.z[i], STARTS.V[i], STARTS.gamma[i], start.alpha_rad[i], 0.0]
        ref = solve_ivp(rhs, (0.0, plant.t_s), s0, method="DOP853", rtol=1e-11, atol=1e-12).y[:, -1]
        np.testing.assert_allclose(y[[X, Z, V, GAMMA, ALPHA, Q], i], ref, rtol=0.0, atol=1e-7)
    assert abs(y[V, 0] - STARTS.V[0]) > 0.5  # the ramp did act (a headwind growing 1.5 m/s^2)


def _one_minus_cos(t: np.ndarray, before: float, after: float, start_s: float, duration_s: float) -> np.ndarray:
    """A 1-cos change of the wind from ``before`` to ``after`` [m/s] over [start_s, start_s + duration_s]."""
    phase = np.clip((np.asarray(t) - start_s) / duration_s, 0.0, 1.0)
    return before + (after - before) * 0.5 * (1.0 - np.cos(np.pi * phase))


def test_a_gust_leaves_the_ground_velocity_continuous(xml_airframe, isa_300m):
    """A uniform headwind-to-tailwind change (-5 -> +5 m/s along x in 0.5 s), given period by period
    through the compiled step (W_k and the secant rate: a continuous hold).  The wind steps by up
    to 0.31 m/s per period; the ground velocity v_g = V (cos gamma, sin gamma) + W changes only by
    what the forces give: per period, v_g(t_k+1) - v_g(t_k) = the trapezoid of the still-air
    acceleration V_dot (cos, sin) + V gamma_dot (-sin, cos) (eqs. 3, 5) to 5e-5 m/s (measured
    4.6e-6: the trapezoid's error dt^3 |a''| / 12 while the lift collapses; a wind step leaking
    into v_g would show at its size, 0.3 m/s).  And the airspeed drops by about the wind change: the inertia keeps
    the ground speed, so 1 s in V ~ V(0) - 10 m/s (+-1 m/s: drag, thrust and gravity over 0.5 s)."""
    plant = _plant(xml_airframe, isa_300m)
    P = plant.params
    dt = RATES.control_dt_s
    times = np.arange(0, 201) * dt
    wx = _one_minus_cos(times, -5.0, 5.0, 0.5, 0.5)
    plant.set_wind(_wind(wx[0], 0.0))
    start = plant.reset(STARTS)
    step = plant.compiled_step()
    y = np.empty((8, N))
    plant.read_state(y)
    states = [y.copy()]
    for k in range(200):
        step.wind[:] = _wind(wx[k], 0.0, (wx[k + 1] - wx[k]) / dt, 0.0)
        advance_period(step, start.thrust_n, start.elevator_rad, np.zeros(N), y)
        states.append(y.copy())
    plant.advanced_externally(200, start.thrust_n, start.elevator_rad)
    ys = np.array(states)  # (ticks, 8, N)
    ground = np.stack([ys[:, V] * np.cos(ys[:, GAMMA]) + wx[:, None], ys[:, V] * np.sin(ys[:, GAMMA])], axis=1)
    accel = np.empty_like(ground)
    for k in range(ys.shape[0]):
        for i in range(N):
            s = FollowerState(*ys[k, :, i])
            d = derivatives(s, start.thrust_n[i], start.elevator_rad[i], P)
            c, sn = math.cos(s.gamma), math.sin(s.gamma)
            accel[k, :, i] = (d.V * c - s.V * d.gamma * sn, d.V * sn + s.V * d.gamma * c)
    steps = np.diff(ground, axis=0)
    residual = np.abs(steps - 0.5 * (accel[1:] + accel[:-1]) * dt)
    largest_wind_step = np.max(np.abs(np.diff(wx)))
    print(
        f"wind step <= {largest_wind_step:.3f} m/s, ground velocity step <= {np.abs(steps).max():.4f} m/s, "
        f"minus the forces' share <= {residual.max():.2e} m/s"
    )
    assert largest_wind_step > 0.3
    assert residual.max() < 5e-5
    at_1s = int(round(1.0 / dt))
    np.testing.assert_allclose(ys[at_1s, V], STARTS.V - 10.0, atol=1.0)
    out = np.empty((2, N))
    plant.read_wind(out)
    np.testing.assert_allclose(out[0], wx[-1], rtol=0.0, atol=1e-12)


def test_compiled_step_in_wind_equals_the_plants_own_advance(xml_airframe, isa_300m):
    """advance_period on compiled_step() in a varying, per-follower wind flies bit for bit as
    set_wind + advance + read_state."""
    reference, fused = (
        _plant(xml_airframe, isa_300m, RealismOptions()),
        _plant(xml_airframe, isa_300m, RealismOptions()),
    )
    rng = np.random.default_rng(1)
    wind_0 = rng.normal(0.0, 3.0, (len(WIND_FIELDS), N))  # a rotational gust too
    reference.set_wind(wind_0)
    fused.set_wind(wind_0)
    start = reference.reset(STARTS)
    fused.reset(STARTS)
    step = fused.compiled_step()
    a, b = np.empty((8, N)), np.empty((8, N))
    for k in range(100):
        wind = rng.normal(0.0, 3.0, (len(WIND_FIELDS), N))
        thrust = start.thrust_n + 10.0 * np.sin(0.1 * k)
        reference.set_wind(wind)
        reference.advance(thrust, start.elevator_rad)
        reference.read_state(a)
        step.wind[:] = wind
        advance_period(step, thrust, start.elevator_rad, np.zeros(N), b)
        assert np.array_equal(a, b), f"tick {k}"


def test_wind_calls_are_checked(xml_airframe, isa_300m):
    still = _plant(xml_airframe, isa_300m, wind=False)
    with pytest.raises(ConfigError, match="not enabled"):
        still.set_wind(_wind(1.0, 0.0))
    out = np.ones((2, N))
    still.read_wind(out)
    assert not out.any()
    windy = _plant(xml_airframe, isa_300m)
    with pytest.raises(ConfigError, match="shape"):
        windy.set_wind(np.zeros((2, N)))
    with pytest.raises(ConfigError, match="finite"):
        windy.set_wind(_wind(math.nan, 0.0))
    windy.reset(STARTS)
    with pytest.raises(ConfigError, match="before reset"):
        windy.enable_wind()
