"""Tests of the comparison variants: saturation handling none / IDSBC / DSBC / ASBC (Figs. 10, 13),
plain backstepping (Fig. 14) and APF (Fig. 15), each against its published equations.

References are named in each module's docstring; the kinematic closed loops integrate
p_dot = p_dot_des exactly (a point that flies the command).  The saturation channels are
per-follower scalar functions (``<kind>_start / _output / _compensation / _step``), called here
one follower at a time; the suite runs compiled and with NUMBA_DISABLE_JIT=1.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from controller.errors import ConfigError
from controller.jit import jit_uncached
from controller.position_apf import (
    ApfParams,
    apf_position_command,
    apf_relative_velocity,
    head_on_equilibrium,
    repulsion,
)
from controller.position_backstepping import (
    BacksteppingParams,
    backstepping_position_command,
    backstepping_relative_velocity,
)
from controller.position_error import SlotGeometry
from controller.position_law import (
    FollowerKinematics,
    PositionCommand,
    PositionLawParams,
    PositionTerms,
    paper_position_command,
)
from controller.prescribed_performance import PerformanceBoundParams
from controller.saturation import ElevatorDynamicsParams, ThrustDynamicsParams
from controller.saturation_asbc import (
    ASBC_CHEN2011,
    ASBC_LINEAR,
    AsbcParams,
    AsbcState,
    asbc_compensation,
    asbc_output,
    asbc_start,
    asbc_step,
    auxiliary_rate,
)
from controller.saturation_dsbc import (
    DsbcParams,
    DsbcState,
    dsbc_compensation,
    dsbc_output,
    dsbc_start,
    dsbc_step,
    dsbc_step_intermediate,
    reachable_input_bound,
    reachable_input_bound_discrete,
)
from controller.saturation_idsbc import IdsbcState, idsbc_compensation, idsbc_output, idsbc_start, idsbc_step
from controller.saturation_none import (
    InputLimits,
    NoSaturationState,
    check_dt,
    none_compensation,
    none_exceeds,
    none_output,
    none_start,
    none_step,
)

DT = 0.01
ELEVATOR = InputLimits(-0.8, 0.8)
THRUST = InputLimits(0.0, 120.0)

# Table 1 and Section 4 (as in test_position_law.py).
P0 = np.array([[-8.0, -8.0], [-10.0, 4.0], [-12.0, 3.0], [-9.0, 12.0]])
D_IL = np.array([[2.5, -5.0], [2.5, 5.0], [-2.5, 0.0], [-2.5, 10.0]])
PL0 = np.array([10.0, 0.0])
GEO = SlotGeometry(P0 - PL0 - D_IL, np.full(4, 0.5))
V = np.full(4, 30.0)
GAMMA = np.zeros(4)


def leader_position(t: float) -> np.ndarray:
    """p_l(t) of Section 4: p_l(0) = [10, 0], p_l_dot = [30, 0.1 sin(0.2 t)]."""
    return PL0 + np.array([30.0 * t, 0.5 * (1.0 - np.cos(0.2 * t))])


def leader_velocity(t: float) -> np.ndarray:
    return np.array([30.0, 0.1 * np.sin(0.2 * t)])


# -- the common interface and `none` ------------------------------------------------------------

CHANNELS = {
    "none": (none_start, none_output, none_compensation, none_step, NoSaturationState),
    "idsbc": (idsbc_start, idsbc_output, idsbc_compensation, idsbc_step, IdsbcState),
    "dsbc": (dsbc_start, dsbc_output, dsbc_compensation, dsbc_step, DsbcState),
    "asbc": (asbc_start, asbc_output, asbc_compensation, asbc_step, AsbcState),
}


def _parameters(function) -> list[str]:
    return list(inspect.signature(getattr(function, "py_func", function)).parameters)


def test_variant_every_channel_offers_the_common_interface() -> None:
    roles = (
        ["initial_input", "rec"],
        ["state", "rec"],
        ["state", "rec"],
        ["state", "desired", "desired_rate", "error", "input_gain", "dt", "rec"],
    )
    cases = [
        ("none", ELEVATOR.record(), 0.1),
        ("idsbc", ElevatorDynamicsParams().record(), 0.1),
        ("idsbc", ThrustDynamicsParams().record(), 13.0),
        ("dsbc", DsbcParams().record(ELEVATOR), 0.1),
        ("asbc", AsbcParams().record(THRUST), 13.0),
    ]
    for kind, rec, u0 in cases:
        start, output, compensation, step, state_type = CHANNELS[kind]
        assert [_parameters(f) for f in (start, output, compensation, step)] == list(roles), kind
        for desired in (0.1, -0.2, 0.3):  # one follower at a time
            state = start(u0, rec)
            assert output(state, rec) == pytest.approx(u0, rel=1e-14)
            state = step(state, desired, 0.0, 0.0, 1.0, DT, rec)
            assert type(state) is state_type and all(isinstance(v, float) for v in state)
            assert isinstance(output(state, rec), float) and isinstance(compensation(state, rec), float)
    assert set(CHANNELS) == {"none", "idsbc", "dsbc", "asbc"}


def test_variant_none_passes_the_desired_input_through_and_flags_exceedance() -> None:
    # Fig. 10: without saturation handling the commands leave the limits; none applies them as asked.
    rec = ELEVATOR.record()
    for desired, exceeds in zip((-1.7, 0.3, 2.5), (True, False, True)):
        state = none_step(none_start(0.0, rec), desired, 0.0, 0.0, 1.0, DT, rec)
        assert none_output(state, rec) == desired
        assert none_compensation(state, rec) == 0.0
        assert none_exceeds(state, rec) is exceeds
    for dt in (0.0, -0.01, math.nan, math.inf):  # the callers' check of the period
        with pytest.raises(ConfigError):
            check_dt(dt)


def test_variant_none_follows_the_desired_input_exactly_for_many_steps() -> None:
    # 500 steps of a sine of amplitude 1.5 rad about 0.2 rad (beyond +-0.8 rad on each side):
    # the applied input is the desired one bit for bit, never compensated, and flagged exactly
    # where it leaves the limits.
    rec = ELEVATOR.record()
    state = none_start(0.0, rec)
    flagged = 0
    for m in range(1, 501):
        desired = 0.2 + 1.5 * math.sin(0.03 * m)
        state = none_step(state, desired, 1.5 * 0.03 / DT * math.cos(0.03 * m), 0.4, -26.0, DT, rec)
        assert none_output(state, rec) == desired and none_compensation(state, rec) == 0.0
        assert none_exceeds(state, rec) is (abs(desired) > 0.8)
        flagged += int(none_exceeds(state, rec))
    assert flagged > 100


# -- IDSBC: the paper's dynamic systems (26)-(28), (34)-(36) ---------------------------------------


def _printed_idsbc_step(
    kind: str, u_f: float, zeta: float, chi: float, desired: float, rate_ff: float, error: float, gain: float
) -> tuple[float, float, float]:
    """One Euler step of (24), (26)-(28) (thrust) or (30), (34)-(36) (elevator) written out from the
    printed equations with the paper's own symbols, T_bar = desired - zeta (eq. 25 / 31)."""
    if kind == "thrust":
        p = ThrustDynamicsParams()
        k_zeta, k_error, k_f, g_chi, h_chi, xi = p.k23, p.k24, p.k25, p.g23, p.h23, p.xi4
        u = np.clip(
            p.t_max / 2 + p.t_max / 2 * np.tanh(2 * u_f / p.t_max),
            np.nextafter(p.t_min, np.inf),
            np.nextafter(p.t_max, -np.inf),
        )  # (26)
        sech2 = 1.0 / np.cosh(2 * u_f / p.t_max) ** 2
    else:
        p = ElevatorDynamicsParams()
        k_zeta, k_error, k_f, g_chi, h_chi, xi = p.k37, p.k38, p.k39, p.g37, p.h37, p.xi11
        dmax = p.delta_max
        u = np.clip(dmax * np.tanh(u_f / dmax), -np.nextafter(dmax, 0.0), np.nextafter(dmax, 0.0))  # (34)
        sech2 = 1.0 / np.cosh(u_f / dmax) ** 2
    command = desired - zeta
    e_u = u - command - zeta  # (24) / (30)
    rate = -k_error * e_u - gain * error + rate_ff - k_zeta * zeta - e_u * chi / (2 * xi**2)  # (27) / (35)
    deviation = k_f * sech2 * rate - rate  # u_dot - u_bar_f
    return (
        u_f + DT * k_f * rate,
        zeta + DT * (-k_zeta * zeta + deviation),
        chi + DT * g_chi * (e_u**2 / (2 * xi**2) - h_chi * chi),
    )  # (28) / (36)


@pytest.mark.parametrize("kind", ["thrust", "elevator"])
def test_variant_idsbc_channel_is_the_papers_dynamic_system_step_by_step(kind: str) -> None:
    # Reference: the printed equations written out above, per follower.
    rng = np.random.default_rng(11)
    n, steps = 4, 400
    if kind == "thrust":
        params = ThrustDynamicsParams()
        u0 = np.array([10.0, 40.0, 60.0, 110.0])
        desired = rng.uniform(-20.0, 140.0, (steps, n))  # also beyond the limits
        u_f = 60.0 * np.arctanh((u0 - 60.0) / 60.0)
    else:
        params = ElevatorDynamicsParams()
        u0 = np.array([-0.5, -0.07, 0.0, 0.6])
        desired = rng.uniform(-1.2, 1.2, (steps, n))
        u_f = 0.8 * np.arctanh(u0 / 0.8)
    rate_ff = rng.normal(size=(steps, n))
    error = rng.normal(size=(steps, n))
    gain = rng.uniform(0.01, 30.0, (steps, n))
    rec = params.record()
    for i in range(n):
        state = idsbc_start(float(u0[i]), rec)
        # Inverse maps: np.arctanh against libm's atanh, conditioning <= 1/(1 - 0.917^2) ~ 6: 1e-14.
        assert state == (pytest.approx(u_f[i], rel=1e-14, abs=1e-15), 0.0, 0.0)
        ref = (state.intermediate, 0.0, 0.0)
        for m in range(steps):
            ref = _printed_idsbc_step(kind, *ref, desired[m, i], rate_ff[m, i], error[m, i], gain[m, i])
            state = idsbc_step(state, desired[m, i], rate_ff[m, i], error[m, i], gain[m, i], DT, rec)
            expected = (
                params.t_mid + params.t_half * np.tanh(ref[0] / params.t_half)
                if kind == "thrust"
                else params.delta_max * np.tanh(ref[0] / params.delta_max)
            )
            # Same arithmetic in another order at most: rounding only.
            np.testing.assert_allclose(idsbc_output(state, rec), expected, rtol=1e-13, atol=1e-15)
            np.testing.assert_allclose(idsbc_compensation(state, rec), ref[1], rtol=1e-12, atol=1e-12)
            assert rec.lower < idsbc_output(state, rec) < rec.upper


def test_variant_idsbc_delivers_the_desired_input_at_rest() -> None:
    # Steady state of (24)-(28) for a constant u_d inside the limits: T_bar_f -> 0, Delta -> 0,
    # zeta -> 0 and e_u -> 0, i.e. the loop inverts the tanh map.  After 20 s: < 1e-9 rad.
    rec = ElevatorDynamicsParams(k38=5.0, k39=1.0).record()
    for desired in (0.08, 0.56):  # 0.1 and 0.7 delta_max
        state = idsbc_start(0.0, rec)
        for _ in range(2000):
            state = idsbc_step(state, desired, 0.0, 0.0, 1.0, DT, rec)
        assert idsbc_output(state, rec) == pytest.approx(desired, abs=1e-9)
        assert idsbc_compensation(state, rec) == pytest.approx(0.0, abs=1e-9)


def test_variant_idsbc_thrust_stays_inside_its_limits_and_tracks_a_feasible_thrust() -> None:
    # Printed thrust gains (Section 4).  (a) 500 steps of a desired thrust that swings 100 N about
    # 60 N (beyond both limits) with its exact rate: T stays strictly inside (0, 120) N, although
    # T_f and zeta wind up.  (b) From trim 13 N, a constant 100 N: |T - 100| < 0.1 N after 5 s
    # (measured 0.046 N; the error decays at about 1 1/s) and stays monotone.
    rec = ThrustDynamicsParams().record()
    state = idsbc_start(13.0, rec)
    for m in range(1, 501):
        t = m * DT
        state = idsbc_step(state, 60.0 + 100.0 * math.sin(2.0 * t), 200.0 * math.cos(2.0 * t), 0.0, 1.0, DT, rec)
        assert 0.0 < idsbc_output(state, rec) < 120.0
    with pytest.raises(ConfigError, match="strictly inside"):
        idsbc_start(120.0, rec)
    with pytest.raises(ConfigError, match="strictly inside"):
        idsbc_start(-1.0, rec)
    assert idsbc_start(60.0, rec) == (0.0, 0.0, 0.0)  # the paper's zero initial input
    state = idsbc_start(13.0, rec)
    previous = 13.0
    for _ in range(500):
        state = idsbc_step(state, 100.0, 0.0, 0.0, 1.0, DT, rec)
        thrust = idsbc_output(state, rec)
        assert previous < thrust < 100.0
        previous = thrust
    assert 100.0 - thrust < 0.1


# -- DSBC ------------------------------------------------------------------------------------------

# Up to 1e100: beyond ~1e300 v itself overflows to inf in a few steps and inf - inf is NaN.
FINITE = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e100, max_value=1e100)


@settings(max_examples=100, deadline=None)
@given(desired=st.lists(FINITE, min_size=1, max_size=30), omega=st.lists(FINITE, min_size=1, max_size=30))
def test_variant_dsbc_input_stays_strictly_inside_the_limits_for_any_input(
    desired: list[float], omega: list[float]
) -> None:
    rec = DsbcParams(u_max=0.8).record()
    state = dsbc_start(0.0, rec)
    for x, w in zip(desired, omega):
        state = dsbc_step(state, x, w, 0.0, 1.0, DT, rec)
        assert -0.8 < dsbc_output(state, rec) < 0.8
    state = dsbc_start(0.0, rec)
    for w in omega:
        state = dsbc_step_intermediate(state, w, DT, rec)
        assert -0.8 < dsbc_output(state, rec) < 0.8


def test_variant_dsbc_symmetric_limits_only_and_its_laws_by_hand() -> None:
    with pytest.raises(ConfigError, match="symmetric"):
        DsbcParams.from_limits(THRUST)
    with pytest.raises(ConfigError, match="symmetric"):
        DsbcParams().record(THRUST)
    params = DsbcParams.from_limits(ELEVATOR, c=2.0, k=3.0)
    assert params.u_max == 0.8
    rec = params.record()
    assert DsbcParams(u_max=0.3, c=2.0, k=3.0).record(ELEVATOR) == rec  # the channel's limits win
    assert (rec.open_lower, rec.open_upper) == (-np.nextafter(0.8, 0.0), np.nextafter(0.8, 0.0))
    u0 = np.array([0.2, -0.5])
    v0 = 0.8 * np.arctanh(u0 / 0.8)
    u_d, u_d_dot, e, g = np.array([0.3, 0.7]), np.array([0.1, -0.2]), np.array([0.05, -0.4]), np.array([2.0, 26.0])
    omega = 2.0 * v0 - 3.0 * (v0 - u_d) + u_d_dot - g * e  # (*) of saturation_dsbc
    v1 = v0 + DT * (-2.0 * v0 + omega)
    for i in range(2):
        state = dsbc_start(float(u0[i]), rec)
        assert state.intermediate == pytest.approx(v0[i], rel=1e-15)
        state = dsbc_step(state, u_d[i], u_d_dot[i], e[i], g[i], DT, rec)
        assert state.intermediate == pytest.approx(v1[i], rel=1e-14)
        assert dsbc_output(state, rec) == pytest.approx(0.8 * np.tanh(v1[i] / 0.8), rel=1e-14)
        assert dsbc_compensation(state, rec) == 0.0
    with pytest.raises(ConfigError, match="strictly inside"):
        dsbc_start(-0.8, rec)


def test_variant_dsbc_time_varying_upper_bound_of_the_dynamic_system() -> None:
    # The bound the paper criticises: from v(0) = 0, with |omega| <= omega_bar, |u(t)| can reach
    # only u_bar(t) = u_M tanh(omega_bar (1 - e^{-ct}) / (c u_M)).  Elevator, c = 1 1/s,
    # omega_bar = 1 rad/s: u_bar = 0.0947, 0.365, 0.527, 0.679 rad at t = 0.1, 0.5, 1 s, inf
    # (u_M = 0.8 rad): insufficient input in the primary stage.
    rec = DsbcParams(u_max=0.8, c=1.0).record()
    np.testing.assert_allclose(
        reachable_input_bound(np.array([0.1, 0.5, 1.0, np.inf]), 0.0, 1.0, rec),
        [0.09472, 0.36454, 0.52680, 0.67863],
        atol=5e-6,
    )
    rng = np.random.default_rng(5)
    n, steps = 200, 300
    states = [dsbc_start(0.0, rec) for _ in range(n)]
    extreme = dsbc_start(0.0, rec)
    for m in range(1, steps + 1):
        omega = rng.uniform(-1.0, 1.0, n)
        states = [dsbc_step_intermediate(s, w, DT, rec) for s, w in zip(states, omega)]
        u = np.array([dsbc_output(s, rec) for s in states])
        extreme = dsbc_step_intermediate(extreme, 1.0, DT, rec)
        bound = reachable_input_bound_discrete(m, DT, 0.0, 1.0, rec)
        assert np.all(np.abs(u) <= bound * (1 + 1e-14))
        np.testing.assert_allclose(dsbc_output(extreme, rec), bound, rtol=1e-12)  # omega = omega_bar attains it
        # Euler vs continuous: within O(c dt) relative.
        np.testing.assert_allclose(bound, reachable_input_bound(m * DT, 0.0, 1.0, rec), rtol=0.01)


def test_variant_dsbc_delivers_insufficient_input_where_large_inputs_are_needed() -> None:
    # At rest v -> u_d, so DSBC delivers u_M tanh(u_d / u_M): 13.66 % short at 0.7 u_M, 0.33 % at
    # 0.1 u_M; IDSBC with the same k delivers u_d (test above).  With a desired input that starts
    # near the limit and decays (T in Fig. 9), DSBC's shortfall is large first and vanishes later.
    rec = DsbcParams(u_max=0.8, c=1.0, k=5.0).record(ELEVATOR)
    for desired, short in ((0.08, 0.0033), (0.56, 0.1366)):
        state = dsbc_start(0.0, rec)
        for _ in range(2000):
            state = dsbc_step(state, desired, 0.0, 0.0, 1.0, DT, rec)
        assert dsbc_output(state, rec) == pytest.approx(0.8 * np.tanh(desired / 0.8), rel=1e-9)
        assert 1.0 - dsbc_output(state, rec) / desired == pytest.approx(short, abs=5e-5)

    idsbc_rec = ElevatorDynamicsParams(k38=5.0, k39=1.0).record()
    dsbc, idsbc = dsbc_start(0.0, rec), idsbc_start(0.0, idsbc_rec)
    shortfall = {}
    for m in range(1, 1501):
        t = m * DT
        u_d = 0.76 * np.exp(-t / 3.0)
        rate = -u_d / 3.0
        dsbc = dsbc_step(dsbc, u_d, rate, 0.0, 1.0, DT, rec)
        idsbc = idsbc_step(idsbc, u_d, rate, 0.0, 1.0, DT, idsbc_rec)
        if m in (100, 200, 1000):
            shortfall[m] = (1 - dsbc_output(dsbc, rec) / u_d, 1 - idsbc_output(idsbc, idsbc_rec) / u_d)
    # Measured (1 - u / u_d): t = 1 s (u_d = 0.545 rad): DSBC 13.8 % short, IDSBC 2.3 % over;
    # t = 2 s: 7.5 % short vs 1.8 % over; t = 10 s (0.027 rad): 0.38 % vs 0.42 % (both the Euler
    # ramp lag).
    assert shortfall[100][0] == pytest.approx(0.138, abs=0.002)
    assert shortfall[200][0] == pytest.approx(0.075, abs=0.002)
    assert abs(shortfall[100][1]) < 0.03 and abs(shortfall[200][1]) < 0.02
    assert abs(shortfall[1000][0]) < 0.005 and abs(shortfall[1000][0] - shortfall[1000][1]) < 0.001


def test_variant_dsbc_stays_strictly_inside_the_limits_through_a_long_saturation() -> None:
    # 500 steps of a desired elevator of amplitude 3 rad (almost 4 u_M) with its exact rate and a
    # cross term: u stays strictly inside (-0.8, 0.8) rad, and comes within 2.5 % of each limit
    # (measured -0.79994 and 0.78848 rad: the tanh model saturates smoothly, short of the limit).
    rec = DsbcParams().record(ELEVATOR)
    state = dsbc_start(-0.07, rec)
    low, high = 0.0, 0.0
    for m in range(1, 501):
        t = m * DT
        state = dsbc_step(state, 3.0 * math.sin(1.5 * t), 4.5 * math.cos(1.5 * t), 0.2, 26.0, DT, rec)
        u = dsbc_output(state, rec)
        assert -0.8 < u < 0.8
        low, high = min(low, u), max(high, u)
    assert low < -0.78 and high > 0.78


# -- ASBC: Chen, Ge, Ren (2011) ------------------------------------------------------------------------


def test_variant_asbc_zeta_dynamics_by_hand_integration() -> None:
    # zeta_dot = -k zeta - (|e g du| + 0.5 (g du)^2)/zeta + g du for |zeta| >= sigma, written out.
    rec = AsbcParams(limits=ELEVATOR, k=2.0, sigma=1e-3).record()
    zeta0 = 0.4
    state = asbc_start(0.0, rec)._replace(zeta=zeta0)
    zeta, b = zeta0, -26.0
    for m in range(300):
        v = 1.5 * np.cos(0.02 * m)  # beyond +-0.8 most of the time
        e = 0.3 * np.sin(0.05 * m)
        state = asbc_step(state, v, 0.0, e, b, DT, rec)
        du = min(max(v, -0.8), 0.8) - v
        assert asbc_output(state, rec) == min(max(v, -0.8), 0.8)  # the applied input is the hard-saturated command
        if abs(zeta) >= 1e-3:
            zeta = zeta + DT * (-2.0 * zeta - (abs(e * b * du) + 0.5 * (b * du) ** 2) / zeta + b * du)
        np.testing.assert_allclose(state.zeta, zeta, rtol=1e-13, atol=1e-15)
        assert asbc_compensation(state, rec) == state.zeta
    assert state.zeta != zeta0


def test_variant_asbc_zeta_without_saturation() -> None:
    # Delta u = 0: zeta stays 0 from 0, and from zeta(0) = 0.2 it decays as (1 - k dt)^m until it
    # enters the sigma-ball, where the published form freezes it.
    rec = AsbcParams(limits=THRUST, k=1.0, sigma=0.01).record()
    states = [asbc_start(13.0, rec)._replace(zeta=z0) for z0 in (0.0, 0.2)]
    frozen = int(np.ceil(np.log(0.01 / 0.2) / np.log(1 - DT)))  # 299: first step with 0.2 (0.99)^m < sigma
    for m in range(1, 501):
        desired = (13.0 + 5 * np.sin(0.01 * m), 60.0)
        states = [asbc_step(s, d, 0.0, 1.0, 1.0, DT, rec) for s, d in zip(states, desired)]
        assert [asbc_output(s, rec) for s in states] == list(desired)
        expected = 0.2 * (1 - DT) ** min(m, frozen)
        np.testing.assert_allclose([s.zeta for s in states], [0.0, expected], rtol=1e-12, atol=0)
    assert states[1].zeta < rec.sigma
    assert [s.delta_u for s in states] == [0.0, 0.0]


def test_variant_asbc_published_form_never_engages_from_zero() -> None:
    # The paper's criticism (Section 1, Remark 4): from zeta(0) = 0 the switched system stays at 0
    # through any saturation; the continuous form integrates g du: zeta_m = (g du / k)(1 - (1 - k dt)^m).
    for form, expected in (("chen2011", lambda m: 0.0), ("linear", lambda m: (2.0 * -0.4 / 1.0) * (1 - (1 - DT) ** m))):
        rec = AsbcParams(limits=ELEVATOR, k=1.0, form=form).record()
        state = asbc_start(0.0, rec)
        for m in range(1, 301):
            state = asbc_step(state, 1.2, 0.0, 0.5, 2.0, DT, rec)
            np.testing.assert_allclose(state.zeta, expected(m), rtol=1e-12, atol=0)


def test_variant_asbc_lyapunov_decrease_of_the_published_form() -> None:
    # Chen, Ge, Ren's purpose of the two extra terms: plant e_dot = g sat(v), plain law
    # g v = -k_e e, V = e^2/2 + zeta^2/2:  V_dot <= -k_e e^2 - (k - 1/2) zeta^2 where |zeta| >= sigma.
    params = AsbcParams(limits=ELEVATOR, k=1.0, sigma=1e-3)
    rec = params.record()
    g, k_e = 2.0, 3.0
    state = asbc_start(0.0, rec)._replace(zeta=0.5)
    e = 4.0
    saturated = 0
    for _ in range(1000):
        v = -k_e * e / g
        du = min(max(v, -0.8), 0.8) - v
        v_dot = e * g * (v + du) + state.zeta * auxiliary_rate(state.zeta, e, du, g, rec)
        if abs(state.zeta) >= params.sigma:
            assert v_dot <= -k_e * e**2 - (params.k - 0.5) * state.zeta**2 + 1e-12
        state = asbc_step(state, v, 0.0, e, g, DT, rec)
        saturated += int(state.delta_u != 0.0)
        e = e + DT * g * asbc_output(state, rec)
    assert saturated > 50  # the check below runs through a saturation episode
    # Pointwise inequality on a grid of states (exact algebra, no integration error):
    rng = np.random.default_rng(2)
    e = rng.uniform(-5, 5, 2000)
    zeta = rng.choice([-1, 1], 2000) * rng.uniform(1e-3, 3, 2000)
    v = -k_e * e / g
    du = np.clip(v, -0.8, 0.8) - v
    rate = np.array([auxiliary_rate(z, ei, d, g, rec) for z, ei, d in zip(zeta, e, du)])
    v_dot = e * g * (v + du) + zeta * rate
    assert np.all(v_dot <= -k_e * e**2 - (params.k - 0.5) * zeta**2 + 1e-12)


def test_variant_asbc_compensated_error_is_free_of_saturation() -> None:
    # form "linear" and the law g v = -k_e (e - zeta) - k zeta: z = e - zeta obeys z_dot = -k_e z,
    # in Euler form z_m = z_0 (1 - k_e dt)^m exactly (rounding), although the input saturates.
    params = AsbcParams(limits=ELEVATOR, k=1.0, form="linear")
    rec = params.record()
    g, k_e = 2.0, 2.0
    state = asbc_start(0.0, rec)
    e = 10.0
    saturated = 0
    for m in range(1, 1501):
        zeta = asbc_compensation(state, rec)
        v = (-k_e * (e - zeta) - params.k * zeta) / g
        state = asbc_step(state, v, 0.0, e, g, DT, rec)
        saturated += int(state.delta_u != 0.0)
        e = e + DT * g * asbc_output(state, rec)
        np.testing.assert_allclose(e - asbc_compensation(state, rec), 10.0 * (1 - k_e * DT) ** m, rtol=1e-9, atol=1e-12)
    assert saturated > 100


def test_variant_asbc_applies_the_hard_saturated_input_for_many_steps() -> None:
    # 500 steps of a desired thrust swinging 100 N about 60 N, both forms: the applied input is
    # sat(desired), inside the closed interval [0, 120] N, equal to the desired input where that
    # lies inside and on a limit where it does not; Delta u = sat(v) - v exactly.
    for form in ("chen2011", "linear"):
        rec = AsbcParams(k=1.0, form=form).record(THRUST)
        state = asbc_start(13.0, rec)
        on_limit = 0
        for m in range(1, 501):
            desired = 60.0 + 100.0 * math.sin(0.02 * m)
            state = asbc_step(state, desired, 0.0, 0.5, 0.07, DT, rec)
            u = asbc_output(state, rec)
            assert 0.0 <= u <= 120.0
            assert u == (desired if 0.0 <= desired <= 120.0 else (0.0 if desired < 0.0 else 120.0))
            assert state.delta_u == u - desired
            on_limit += int(u in (0.0, 120.0))
        assert on_limit > 100
        assert math.isfinite(state.zeta)


def test_variant_asbc_parameter_checks() -> None:
    with pytest.raises(ConfigError, match="1/2"):
        AsbcParams(k=0.5)
    with pytest.raises(ConfigError, match="form"):
        AsbcParams(form="hold")  # type: ignore[arg-type]
    assert AsbcParams().record(THRUST)[:2] == (0.0, 120.0)  # the channel's limits win
    assert AsbcParams().record()[:2] == (-0.8, 0.8)
    assert AsbcParams(form="linear").record().form == ASBC_LINEAR
    assert AsbcParams().record().form == ASBC_CHEN2011
    assert asbc_start(150.0, AsbcParams().record(THRUST)) == (120.0, 0.0, 0.0)  # start from sat(u0)


# -- the channels inside a compiled kernel ----------------------------------------------------------


@jit_uncached  # it takes the channel's kernels as arguments: not cacheable
def _fly_channel(
    start, step, output, compensation, u0, desired, desired_rate, error, input_gain, dt, rec, applied, compensated
):
    """What a per-tick kernel does with a channel: each follower i from u0[i], one step per row."""
    for i in range(u0.shape[0]):
        state = start(u0[i], rec)
        for m in range(desired.shape[0]):
            state = step(state, desired[m, i], desired_rate[m, i], error[m, i], input_gain[m, i], dt, rec)
            applied[m, i] = output(state, rec)
            compensated[m, i] = compensation(state, rec)


@pytest.mark.parametrize("kind", ["none", "idsbc", "dsbc", "asbc"])
def test_variant_channels_run_inside_a_kernel_as_one_follower_at_a_time(kind: str) -> None:
    # The same functions called from a kernel (compiled, or plain Python with the JIT off) and
    # called one by one from here give the same values bit for bit.
    rec = {
        "none": ELEVATOR.record(),
        "idsbc": ElevatorDynamicsParams().record(),
        "dsbc": DsbcParams().record(ELEVATOR),
        "asbc": AsbcParams().record(ELEVATOR),
    }[kind]
    start, output, compensation, step, _ = CHANNELS[kind]
    rng = np.random.default_rng(3)
    steps, n = 300, 3
    u0 = np.array([-0.3, 0.0, 0.5])
    desired, rate = rng.uniform(-1.2, 1.2, (steps, n)), rng.normal(size=(steps, n))
    error, gain = rng.normal(size=(steps, n)), rng.uniform(1.0, 30.0, (steps, n))
    applied, compensated = np.zeros((steps, n)), np.zeros((steps, n))
    _fly_channel(start, step, output, compensation, u0, desired, rate, error, gain, DT, rec, applied, compensated)
    for i in range(n):
        state = start(float(u0[i]), rec)
        for m in range(steps):
            state = step(state, desired[m, i], rate[m, i], error[m, i], gain[m, i], DT, rec)
            assert (applied[m, i], compensated[m, i]) == (output(state, rec), compensation(state, rec))
    if kind != "none":
        assert np.all((applied >= -0.8) & (applied <= 0.8))


# -- plain backstepping (Fig. 14) -------------------------------------------------------------------

GEO_REC = GEO.record()
PERF_REC = PerformanceBoundParams().record()


def _kinematics(
    e: np.ndarray, p_d_dot: np.ndarray, i: int, speed: float = 30.0, gamma: float = 0.0
) -> FollowerKinematics:
    """Follower i's kinematics for e_ip = e[i] and p_dot_id = p_d_dot[i]."""
    return FollowerKinematics(
        float(e[i, 0]), float(e[i, 1]), float(p_d_dot[i, 0]), float(p_d_dot[i, 1]), float(speed), float(gamma)
    )


def _p_dot_des(command: PositionCommand) -> list[float]:
    return [command.p_dot_des_x, command.p_dot_des_z]


def _fly(params: BacksteppingParams, p0: np.ndarray, p_d, p_d_dot, t_end: float, geometry: SlotGeometry = GEO):
    """Kinematic point: p_dot = p_dot_des of the backstepping law exactly (solve_ivp, rtol 1e-10),
    follower by follower."""
    n = p0.shape[0]
    rec, geo_rec = params.record(), geometry.record()

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        e, pdd = y.reshape(n, 2) - p_d(t), p_d_dot(t)
        return np.array(
            [
                _p_dot_des(backstepping_position_command(i, _kinematics(e, pdd, i), t, geo_rec, PERF_REC, rec))
                for i in range(n)
            ]
        ).ravel()

    return solve_ivp(rhs, (0.0, t_end), p0.ravel(), rtol=1e-10, atol=1e-10, dense_output=True, max_step=0.1)


def test_variant_backstepping_tracks_exponentially_at_rate_k1() -> None:
    # k2 = 0: e_dot = -k1 e exactly, so e(t) = e(0) exp(-k1 t) (closed form), leader moving.
    k1 = 1.3
    pd = lambda t: leader_position(t) + D_IL  # noqa: E731
    pdd = lambda t: np.tile(leader_velocity(t), (4, 1))  # noqa: E731
    sol = _fly(BacksteppingParams(k1=k1, k2=0.0), P0, pd, pdd, 5.0)
    for t in (0.5, 2.0, 5.0):
        e = sol.sol(t).reshape(4, 2) - pd(t)
        np.testing.assert_allclose(e, (P0 - pd(0.0)) * np.exp(-k1 * t), rtol=1e-7, atol=1e-8)


def test_variant_backstepping_norm_sig_finite_time_closed_form() -> None:
    # sig_mode="norm": straight lines, ||e||^(1-r) = (||e0||^(1-r) + k2/k1) exp(-(1-r) k1 t) - k2/k1.
    k1, k2, r = 0.3, 0.2, 7.0 / 9.0
    params = BacksteppingParams(k1=k1, k2=k2, r=r, sig_mode="norm")
    pd = lambda t: leader_position(t) + D_IL  # noqa: E731
    pdd = lambda t: np.tile(leader_velocity(t), (4, 1))  # noqa: E731
    sol = _fly(params, P0, pd, pdd, 6.0)
    e0 = P0 - pd(0.0)
    n0 = np.linalg.norm(e0, axis=1)
    for t in (1.0, 3.0, 6.0):
        e = sol.sol(t).reshape(4, 2) - pd(t)
        closed = ((n0 ** (1 - r) + k2 / k1) * np.exp(-(1 - r) * k1 * t) - k2 / k1) ** (1 / (1 - r))
        np.testing.assert_allclose(np.linalg.norm(e, axis=1), closed, rtol=1e-7)
        np.testing.assert_allclose(e / np.linalg.norm(e, axis=1, keepdims=True), e0 / n0[:, None], atol=1e-8)


def test_variant_backstepping_relative_velocity_by_hand() -> None:
    # u = -k1 e - k2 sig^r(e): element-wise sign(e)|e|^r as printed, or e ||e||^(r-1) for "norm".
    e = np.array([[3.0, -4.0], [-0.2, 0.0], [0.0, 0.0]])
    for mode in ("elementwise", "norm"):
        rec = BacksteppingParams(k1=1.5, k2=0.7, r=0.6, sig_mode=mode).record()
        for e_x, e_z in e.tolist():
            v = np.array([e_x, e_z])
            norm = np.linalg.norm(v)
            sig = np.sign(v) * np.abs(v) ** 0.6 if mode == "elementwise" else v * (norm**-0.4 if norm > 0 else 0.0)
            np.testing.assert_allclose(backstepping_relative_velocity(e_x, e_z, rec), -1.5 * v - 0.7 * sig, rtol=1e-14)


def test_variant_backstepping_result_fields_match_position_law() -> None:
    # Logged geometry (l, l1, eps, rho, f_ie, S_ie, mu, V_i1) computed as eq. (23)'s kernel does
    # (the same section_terms: bit for bit); g_ip^-1 and the speed bound as there.
    rng = np.random.default_rng(4)
    t = 1.7
    pd = leader_position(t) + D_IL
    p = pd + rng.uniform(-0.3, 0.3, (4, 2)) + GEO.b_along * -3.0
    speed, gamma = rng.uniform(22, 38, 4), rng.uniform(-0.2, 0.2, 4)
    pdd = np.tile(leader_velocity(t), (4, 1))
    e = p - pd
    rec = BacksteppingParams(max_relative_speed=3.0).record()
    law_rec = PositionLawParams(k15=0.0).record()
    for i in range(4):
        kin = _kinematics(e, pdd, i, speed[i], gamma[i])
        ours = backstepping_position_command(i, kin, t, GEO_REC, PERF_REC, rec)
        ref = paper_position_command(i, kin, t, GEO_REC, PERF_REC, law_rec)
        assert type(ours) is PositionCommand and type(ours.terms) is PositionTerms
        for name in PositionTerms._fields:
            assert getattr(ours.terms, name) == getattr(ref.terms, name), name
        assert (ours.varpi, ours.varpi_dot) == (ref.varpi, ref.varpi_dot)
        assert ours.speed_command * np.cos(gamma[i]) == pytest.approx(ours.p_dot_des_x, rel=1e-14)
        assert ours.flight_path_command * speed[i] == pytest.approx(ours.p_dot_des_z, rel=1e-14)
        assert (ours.p_dot_des_x - pdd[i, 0], ours.p_dot_des_z - pdd[i, 1]) == pytest.approx(
            (ours.u_x, ours.u_z), rel=1e-14, abs=1e-14
        )
        u, u_raw = np.array([ours.u_x, ours.u_z]), np.array([ours.u_raw_x, ours.u_raw_z])
        assert np.linalg.norm(u) <= 3.0 * (1 + 1e-15) and ours.speed_limited
        cosine = u @ u_raw / (np.linalg.norm(u) * np.linalg.norm(u_raw))
        assert cosine == pytest.approx(1.0, rel=1e-14)
        # The geometry enters the log only: another b_i, c_i leaves the command bit for bit.
        other = SlotGeometry(GEO.b * 1.5, GEO.c * 0.8).record()
        moved = backstepping_position_command(i, kin, t, other, PERF_REC, rec)
        assert moved.terms != ours.terms
        assert moved._replace(terms=ours.terms) == ours


def _min_separations(sol, t_end: float) -> dict[tuple[int, int], tuple[float, float]]:
    """(min distance [m], its time [s]) per pair (1-based) on 20001 instants of [0, t_end]."""
    t = np.linspace(0.0, t_end, 20001)
    y = sol.sol(t).T.reshape(-1, 4, 2)
    out = {}
    for i in range(4):
        for j in range(i + 1, 4):
            d = np.linalg.norm(y[:, i] - y[:, j], axis=1)
            k = int(np.argmin(d))
            out[(i + 1, j + 1)] = (float(d[k]), float(t[k]))
    return out


@pytest.mark.parametrize(
    ("params", "t_end", "closest"),
    [
        # printed gains k11, k12 on e_ip, element-wise sig, unbounded (the printed form of (23) minus S, eps)
        (BacksteppingParams(), 10.0, ((2, 4), 6.627, 0.20)),
        # the gains and bound the formation controller flies (docs/controller.md)
        (BacksteppingParams(k1=0.3, k2=0.2, sig_mode="norm", max_relative_speed=3.0), 20.0, ((2, 4), 5.736, 5.22)),
    ],
)
def test_variant_backstepping_table1_separations_claim6(params, t_end, closest) -> None:
    # Claim 6 (Fig. 14): without Algorithm 1 and collision avoidance, 3 and 4 collide at ~2 s and
    # 1 and 2 at ~2.7 s.  Kinematically (followers by index, which is also what Algorithm 1 gives
    # on Table 1) it does not reproduce: 3-4 are closest at t = 0 (sqrt(90) = 9.487 m) and 1-2
    # approach their slot spacing of 10 m from above; the closest pair after t = 0 is 2-4.  (2-3
    # start 2.236 m apart and only separate.)  Figures measured on a grid of 20001 instants.
    pd = lambda t: leader_position(t) + D_IL  # noqa: E731
    pdd = lambda t: np.tile(leader_velocity(t), (4, 1))  # noqa: E731
    sol = _fly(params, P0, pd, pdd, t_end)
    sep = _min_separations(sol, t_end)
    assert sep[(1, 2)][0] == pytest.approx(10.0, abs=1e-3) and sep[(1, 2)][0] >= 10.0 - 1e-6
    assert sep[(3, 4)] == pytest.approx((np.sqrt(90.0), 0.0), abs=1e-6)
    assert sep[(2, 3)] == pytest.approx((np.sqrt(5.0), 0.0), abs=1e-6)
    pair, d_min, t_min = closest
    assert sep[pair][0] == pytest.approx(d_min, abs=2e-3)
    assert sep[pair][1] == pytest.approx(t_min, abs=0.02)
    later = {k: v for k, v in sep.items() if v[1] > 0.0}
    assert min(later, key=lambda k: later[k][0]) == pair


# -- APF (Fig. 15) -------------------------------------------------------------------------------------

START = np.array([[0.0, -10.0], [0.0, 10.0]])
GOOD = np.array([[20.0, -5.0], [20.0, 5.0]])
BAD = GOOD[::-1].copy()


def _repulsion(p: np.ndarray, params: ApfParams) -> np.ndarray:
    """repulsion of every UAV i for the positions p (n, 2), stacked (n, 2)."""
    x, z, rec = np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]), params.record()
    return np.array([repulsion(i, x, z, rec) for i in range(p.shape[0])])


def _rk4_apf(
    p0: np.ndarray, slots: np.ndarray, t_end: float, params: ApfParams = ApfParams(), dt: float = 0.02
) -> tuple[np.ndarray, float]:
    """Fixed-step RK4 of p_dot = p_dot_des (static slots); returns (final p (2, 2), min separation).

    The geometry (b_i = p_i(0) - p_id, c_i = 0.5 m) enters the logged terms only."""
    rec, geo_rec = params.record(), SlotGeometry(p0 - slots, np.full(2, 0.5)).record()
    zeros = np.zeros((2, 2))

    def f(p: np.ndarray) -> np.ndarray:
        x, z = np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1])
        e = p - slots
        return np.array(
            [
                _p_dot_des(apf_position_command(i, x, z, _kinematics(e, zeros, i), 0.0, geo_rec, PERF_REC, rec))
                for i in range(2)
            ]
        )

    p = p0.copy()
    d_min = np.inf
    for _ in range(int(round(t_end / dt))):
        k1 = f(p)
        k2 = f(p + 0.5 * dt * k1)
        k3 = f(p + 0.5 * dt * k2)
        k4 = f(p + dt * k3)
        p = p + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        d_min = min(d_min, float(np.linalg.norm(p[0] - p[1])))
    return p, d_min


def test_variant_apf_repulsion_is_minus_the_gradient_of_khatibs_potential() -> None:
    params = ApfParams()
    rng = np.random.default_rng(8)
    p = rng.uniform(-4, 4, (4, 2))

    def potential(q: np.ndarray) -> float:
        total = 0.0
        for i in range(4):
            for j in range(i + 1, 4):
                d = np.linalg.norm(q[i] - q[j])
                if d < params.rho_0:
                    total += 0.5 * params.k_rep * (1 / d - 1 / params.rho_0) ** 2
        return total

    h = 1e-6
    grad = np.zeros_like(p)
    for i in range(4):
        for k in range(2):
            dp = np.zeros_like(p)
            dp[i, k] = h
            grad[i, k] = (potential(p + dp) - potential(p - dp)) / (2 * h)
    np.testing.assert_allclose(_repulsion(p, params), -grad, rtol=1e-6, atol=1e-6)
    far = np.array([[0.0, 0.0], [0.0, 6.5]])
    np.testing.assert_array_equal(_repulsion(far, params), 0.0)
    # u_i = -k_att e_ip + repulsion (the law's relative velocity before any bound).
    x, z, rec = np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]), params.record()
    e = p - GOOD.mean(axis=0)
    for i in range(4):
        np.testing.assert_allclose(
            apf_relative_velocity(i, x, z, e[i, 0], e[i, 1], rec), -params.k_att * e[i] - grad[i], rtol=1e-6, atol=1e-6
        )


def test_variant_apf_bad_allocation_is_stuck() -> None:
    # Fig. 15: crossed slots, head-on meeting, the mirror-symmetric deadlock of
    # k_att (h + 5) = k_rep (1/(2h) - 1/rho_0)/(4h^2): h = 1.5467 m, both 6.547 m from their slots.
    h, rate = head_on_equilibrium(5.0)
    assert h == pytest.approx(1.54667, abs=1e-5) and rate == pytest.approx(1.6164, abs=1e-4)
    p, d_min = _rk4_apf(START, BAD, 40.0)
    assert p[0, 0] == p[1, 0]  # symmetry kept bit for bit by the fixed-step integration
    np.testing.assert_allclose(p, [[20.0, -h], [20.0, h]], atol=1e-8)
    err = np.linalg.norm(p - BAD, axis=1)
    np.testing.assert_allclose(err, 5.0 + h, atol=1e-8)  # 6.547 m each
    assert np.all(err > 5.0)
    assert d_min == pytest.approx(2 * h, abs=0.05)  # closest approach ~3.09 m at the deadlock


def test_variant_apf_good_allocation_converges() -> None:
    # Separation 10 + 10 exp(-k t) >= 10 m > rho_0: no repulsion, e(t) = e(0) exp(-k_att t).
    p, d_min = _rk4_apf(START, GOOD, 40.0)
    np.testing.assert_allclose(
        np.linalg.norm(p - GOOD, axis=1), np.linalg.norm(START - GOOD, axis=1) * np.exp(-0.5 * 40.0), rtol=1e-6
    )
    assert np.all(np.linalg.norm(p - GOOD, axis=1) < 1e-7)
    assert d_min >= 10.0


def test_variant_apf_deadlock_is_a_saddle_not_a_minimum() -> None:
    # Finding: an along-track offset of 1e-6 m grows at 5 k_att / h = 1.62 1/s and the UAVs slide
    # past each other: both reach their crossed slots (errors < 1e-6 m after 60 s).
    start = START.copy()
    start[0, 0] += 1e-6
    p, d_min = _rk4_apf(start, BAD, 60.0)
    assert np.all(np.linalg.norm(p - BAD, axis=1) < 1e-6)
    assert d_min == pytest.approx(3.09, abs=0.05)
