"""Tests of controller.saturation (eqs. 24-28, 30, 34-36), per follower on scalars.

One set of functions serves both inputs: the thrust record (ThrustDynamicsParams().record()) and
the elevator record (ElevatorDynamicsParams().record(), the thrust form of (34)-(36)).  The suite
runs compiled and with NUMBA_DISABLE_JIT=1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from controller.errors import ConfigError
from controller.saturation import (
    ElevatorDynamicsParams,
    IdsbcRecord,
    IdsbcState,
    ThrustDynamicsParams,
    step_thrust_dynamics,
    thrust_deviation,
    thrust_error,
    thrust_from_intermediate,
    thrust_intermediate,
    thrust_rate_command,
    thrust_sensitivity,
)

THRUST = ThrustDynamicsParams().record()
ELEVATOR = ElevatorDynamicsParams().record()
ANY_FLOAT = st.floats(allow_nan=False, allow_infinity=False) | st.sampled_from(
    [0.0, -0.0, 1e300, -1e300, 5e-324, 30.0, -30.0]
)


def _each(function, values, rec: IdsbcRecord) -> np.ndarray:
    """``function(value, rec)`` for each value, one follower at a time."""
    return np.array([function(float(x), rec) for x in values])


@settings(max_examples=500, deadline=None)
@given(x=ANY_FLOAT)
def test_maps_strictly_inside_limits_for_any_finite_input(x: float) -> None:
    assert 0.0 < thrust_from_intermediate(x, THRUST) < 120.0
    assert -0.8 < thrust_from_intermediate(x, ELEVATOR) < 0.8


@settings(max_examples=300, deadline=None)
@given(x=ANY_FLOAT, t_min=st.floats(-200.0, 200.0), span=st.floats(1e-3, 500.0))
def test_asymmetric_thrust_limits_strict(x: float, t_min: float, span: float) -> None:
    params = ThrustDynamicsParams(t_min=t_min, t_max=t_min + span)
    t = thrust_from_intermediate(x, params.record())
    assert params.t_min < t < params.t_max


def test_records_precompute_the_constants_and_the_elevator_is_the_thrust_form() -> None:
    assert (THRUST.mid, THRUST.half, THRUST.two_xi_squared) == (60.0, 60.0, 2.0)
    assert THRUST.open_lower == np.nextafter(0.0, np.inf) and THRUST.open_upper == np.nextafter(120.0, -np.inf)
    assert (ELEVATOR.lower, ELEVATOR.upper, ELEVATOR.mid, ELEVATOR.half) == (-0.8, 0.8, 0.0, 0.8)
    assert ELEVATOR.open_lower == -np.nextafter(0.8, 0.0) and ELEVATOR.open_upper == np.nextafter(0.8, 0.0)
    # (34)-(36) are (26)-(28) with limits +-delta_max and k37.. in the places of k23..
    ep = ElevatorDynamicsParams(delta_max=0.6, k37=1.5, k38=20.0, k39=1.0, g37=3.0, h37=0.2, xi11=2.0)
    tp = ThrustDynamicsParams(t_min=-0.6, t_max=0.6, k23=1.5, k24=20.0, k25=1.0, g23=3.0, h23=0.2, xi4=2.0)
    assert ep.record() == tp.record()
    assert ep.record().two_xi_squared == 8.0
    assert all(isinstance(v, float) for v in THRUST)
    assert THRUST.mid == ThrustDynamicsParams().t_mid and THRUST.half == ThrustDynamicsParams().t_half


def test_maps_match_printed_forms_and_limits() -> None:
    # (26) and (34) as printed, for moderate arguments (no clipping active): rounding only.
    tf = np.linspace(-200.0, 200.0, 81)
    np.testing.assert_allclose(
        _each(thrust_from_intermediate, tf, THRUST), 60.0 + 60.0 * np.tanh(2 * tf / 120.0), rtol=1e-15, atol=1e-13
    )
    df = np.linspace(-3.0, 3.0, 61)
    np.testing.assert_allclose(
        _each(thrust_from_intermediate, df, ELEVATOR), 0.8 * np.tanh(df / 0.8), rtol=1e-15, atol=1e-16
    )
    assert thrust_from_intermediate(0.0, THRUST) == 60.0  # T_f(0) = 0 -> mid-range
    # tanh rounds to 1.0 here; the clip keeps the value one ulp inside.
    assert thrust_from_intermediate(1e4, THRUST) == np.nextafter(120.0, 0.0)
    assert thrust_from_intermediate(-1e4, ELEVATOR) == -np.nextafter(0.8, 0.0)
    assert math.isnan(thrust_from_intermediate(math.nan, THRUST))  # NaN stays NaN


def test_sensitivities_match_derivatives() -> None:
    # Central difference h = 1e-6: truncation h^2 |T'''| / 6 < 1e-12 and rounding 1e-14 / 1e-6;
    # 1e-7 absolute on values in [0, 1].
    tf = np.linspace(-150.0, 150.0, 61)
    h = 1e-6
    fd = (_each(thrust_from_intermediate, tf + h, THRUST) - _each(thrust_from_intermediate, tf - h, THRUST)) / (2 * h)
    np.testing.assert_allclose(_each(thrust_sensitivity, tf, THRUST), fd, atol=1e-7)
    np.testing.assert_allclose(_each(thrust_sensitivity, tf, THRUST), 1.0 / np.cosh(2 * tf / 120.0) ** 2, rtol=1e-13)
    df = np.linspace(-2.0, 2.0, 41)
    fd = (_each(thrust_from_intermediate, df + h, ELEVATOR) - _each(thrust_from_intermediate, df - h, ELEVATOR)) / (
        2 * h
    )
    np.testing.assert_allclose(_each(thrust_sensitivity, df, ELEVATOR), fd, atol=1e-7)
    # No overflow (plain Python's math would raise OverflowError): exp underflows quietly to 0.
    assert thrust_sensitivity(1e300, THRUST) == 0.0
    assert thrust_sensitivity(-1e300, ELEVATOR) == 0.0


def test_inverse_maps_round_trip() -> None:
    # artanh conditioning 1/(1 - x^2) <= 1/(1 - 0.99^2) ~ 50: 1e-12 relative.
    t = np.linspace(1.0, 119.0, 50)
    round_trip = [thrust_from_intermediate(thrust_intermediate(float(x), THRUST), THRUST) for x in t]
    np.testing.assert_allclose(round_trip, t, rtol=1e-12)
    d = np.linspace(-0.79, 0.79, 50)
    round_trip = [thrust_from_intermediate(thrust_intermediate(float(x), ELEVATOR), ELEVATOR) for x in d]
    np.testing.assert_allclose(round_trip, d, rtol=1e-12, atol=1e-15)
    # Outside the open interval, as numpy's arctanh, compiled or not: +-inf on a limit, NaN beyond.
    assert thrust_intermediate(120.0, THRUST) == math.inf and thrust_intermediate(0.0, THRUST) == -math.inf
    assert math.isnan(thrust_intermediate(130.0, THRUST)) and math.isnan(thrust_intermediate(-0.9, ELEVATOR))
    assert thrust_intermediate(60.0, THRUST) == 0.0


def test_rate_commands_by_hand() -> None:
    # (27) corrected: -k24 e_T - g_V e_2 + Tdot_o - k23 zeta - e_T chi / (2 xi4^2), with
    # k24 = 5, k23 = 1, xi4 = 1: -5*2 - 0.07*3 + 4 - 1*0.5 - 2*0.3/2 = -7.01.
    assert thrust_rate_command(2.0, 3.0, 0.07, 4.0, 0.5, 0.3, THRUST) == pytest.approx(-7.01, rel=1e-14)
    # (35) with the elevator record and unit cross-term gain:
    # -k38 e_d - e_6 + ddot_o - k37 zeta_2 - e_d chi10 / (2 xi11^2) with k38 = 5, k37 = 1:
    # -5*0.1 - 0.2 + 0.3 - 1*(-0.05) - 0.1*0.4/2 = -0.37.
    assert thrust_rate_command(0.1, 0.2, 1.0, 0.3, -0.05, 0.4, ELEVATOR) == pytest.approx(-0.37, rel=1e-14)
    assert thrust_error(50.0, 45.0, 2.0) == 3.0
    assert thrust_error(0.1, 0.05, 0.02) == pytest.approx(0.03, rel=1e-14)  # (30)


def test_thrust_euler_step_by_hand() -> None:
    # One step, dt = 0.01, from T_f = 60, zeta = 1, chi = 2 with T_bar_f = 10, e_T = 3.
    # sech^2(60/60) = 0.41997434161402614; Delta_T = (2*0.419974... - 1)*10 = -1.6005131677194772.
    state = IdsbcState(intermediate=60.0, zeta=1.0, chi_hat=2.0)
    new = step_thrust_dynamics(state, 10.0, 3.0, 0.01, THRUST)
    sech2 = 1.0 / np.cosh(1.0) ** 2
    assert sech2 == pytest.approx(0.41997434161402614, rel=1e-15)
    assert isinstance(new, IdsbcState)
    assert new.intermediate == pytest.approx(60.0 + 0.01 * 2 * 10, rel=1e-15)
    assert new.zeta == pytest.approx(1.0 + 0.01 * (-1.0 + (2 * sech2 - 1) * 10), rel=1e-14)
    assert new.chi_hat == pytest.approx(2.0 + 0.01 * 0.01 * (9 / 2 - 0.01 * 2.0), rel=1e-14)
    assert thrust_deviation(60.0, 10.0, THRUST) == pytest.approx(-1.6005131677194772, rel=1e-13)


def test_elevator_euler_step_by_hand() -> None:
    # (34)-(36) with k37 = 1, k39 = 2, g37 = 2, h37 = 0.051, xi11 = 1, delta_max = 0.8.
    state = IdsbcState(intermediate=0.4, zeta=-0.1, chi_hat=0.5)
    new = step_thrust_dynamics(state, -2.0, 0.2, 0.01, ELEVATOR)
    sech2 = 1.0 / np.cosh(0.5) ** 2
    assert new.intermediate == pytest.approx(0.4 + 0.01 * 2 * -2.0, rel=1e-15)
    assert new.zeta == pytest.approx(-0.1 + 0.01 * (0.1 + (2 * sech2 - 1) * -2.0), rel=1e-14)
    assert new.chi_hat == pytest.approx(0.5 + 0.01 * 2.0 * (0.04 / 2 - 0.051 * 0.5), rel=1e-14)
    assert thrust_deviation(0.4, -2.0, ELEVATOR) == pytest.approx((2 * sech2 - 1) * -2.0, rel=1e-14)


def test_euler_updates_converge_to_continuous_solution() -> None:
    # Constant inputs T_bar_f = 30 N/s, e_T = 4 N over 2 s.  Truth: T_f = k25 T_bar_f t exactly,
    # chi_3(t) closed form, zeta_1 from solve_ivp (rtol 1e-11).  Euler is first order: the zeta
    # error at dt = 1e-3 s is < 1e-2 N (measured 5.2e-3 N on zeta ~ -9.4 N) and halves (measured
    # ratio 2.0001, 1.9-2.1 allowed) when dt halves.
    def run(dt: float) -> IdsbcState:
        state = IdsbcState(0.0, 0.0, 0.0)
        for _ in range(int(round(2.0 / dt))):
            state = step_thrust_dynamics(state, 30.0, 4.0, dt, THRUST)
        return state

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        tf = 2.0 * 30.0 * t
        return np.array([-1.0 * z[0] + (2.0 * thrust_sensitivity(float(tf), THRUST) - 1.0) * 30.0])

    zeta_true = solve_ivp(rhs, (0.0, 2.0), [0.0], rtol=1e-11, atol=1e-12).y[0, -1]
    chi_true = (16.0 / 2.0 / 0.01) * (1.0 - np.exp(-0.01 * 0.01 * 2.0))
    coarse, fine = run(1e-3), run(5e-4)
    assert fine.intermediate == pytest.approx(120.0, rel=1e-12)
    err_coarse = abs(coarse.zeta - zeta_true)
    err_fine = abs(fine.zeta - zeta_true)
    assert err_coarse < 1e-2
    assert 1.9 < err_coarse / err_fine < 2.1
    assert coarse.chi_hat == pytest.approx(chi_true, rel=1e-6)


@pytest.mark.parametrize(
    "make",
    [
        lambda: ThrustDynamicsParams(t_min=120.0, t_max=0.0),
        lambda: ThrustDynamicsParams(k25=0.0),
        lambda: ElevatorDynamicsParams(delta_max=-0.8),
        lambda: ElevatorDynamicsParams(xi11=np.inf),
    ],
)
def test_params_validation(make) -> None:
    with pytest.raises(ConfigError):
        make()
