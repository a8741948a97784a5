"""Tests of controller.prescribed_performance (Section 3.1 Step 1, eqs. 14-17).

The kernels are scalar (one follower, one instant); where a check needs a grid or several
followers the test loops and stacks the values with :func:`_map`.  Both lanes run this file:
compiled, and with NUMBA_DISABLE_JIT=1 (plain Python).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controller.errors import ConfigError
from controller.prescribed_performance import (
    PerformanceBoundParams,
    envelope,
    f_tran,
    f_tran_inverse,
    lateral_error,
    lateral_error_from_transformed,
    lateral_unit_vector,
    performance_bound,
    performance_bound_rate,
    sech_squared,
    transformation_gain,
    transformed_error,
    transformed_error_rate,
)

PARAMS = PerformanceBoundParams()
REC = PARAMS.record()


def _map(kernel, *columns) -> np.ndarray:
    """``kernel`` applied to the rows of equal-length 1-D columns (scalars are broadcast), stacked."""
    arrays = np.broadcast_arrays(*(np.asarray(c, dtype=float) for c in columns))
    return np.array([kernel(*row) for row in zip(*(a.ravel().tolist() for a in arrays))])


def test_performance_bound_end_points_and_monotone() -> None:
    # Closed form of Section 3.1; exact at t = 0, and at t = 200 s exp(-100) ~ 4e-44 is below
    # one ulp of varpi_inf, so both comparisons are to rounding (1e-15 relative).
    assert performance_bound(0.0, REC) == pytest.approx(0.5, rel=1e-15)
    assert performance_bound(200.0, REC) == pytest.approx(0.05, rel=1e-15)
    t = np.linspace(0.0, 30.0, 301)
    assert np.all(np.diff([performance_bound(s, REC) for s in t.tolist()]) < 0.0)


def test_performance_bound_rate_matches_central_difference() -> None:
    # Central difference with h = 1e-5 s: truncation h^2/6 |varpi'''| <= 1e-10 * 0.06, rounding
    # ~1e-16/1e-5 = 1e-11; 1e-9 absolute covers both.
    t = np.linspace(0.0, 10.0, 41).tolist()
    h = 1e-5
    fd = [(performance_bound(s + h, REC) - performance_bound(s - h, REC)) / (2 * h) for s in t]
    np.testing.assert_allclose([performance_bound_rate(s, REC) for s in t], fd, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "kwargs",
    [dict(varpi_0=1.0), dict(varpi_0=0.05, varpi_inf=0.05), dict(varpi_inf=0.0), dict(kappa=0.0), dict(kappa=np.nan)],
)
def test_performance_bound_params_rejects_out_of_range(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        PerformanceBoundParams(**kwargs)


def test_record_carries_the_parameters() -> None:
    assert PerformanceBoundParams(0.4, 0.1, 2.0).record() == (0.4, 0.1, 2.0)
    assert all(isinstance(v, float) for v in REC)


@settings(max_examples=200, deadline=None)
@given(
    ratio=st.floats(-0.999, 0.999),
    bound=st.floats(1e-3, 10.0),
)
def test_eps_l_round_trip(ratio: float, bound: float) -> None:
    # l -> eps -> l: tanh(artanh(x)) is accurate to a few ulp of x, so 1e-13 relative to the
    # bound.  eps -> l -> eps: artanh amplifies the ulp error of l by cosh^2(eps) <= 1/(1-0.999^2)
    # = 500, so 1e-12 absolute.
    W = bound
    l = ratio * bound
    eps = transformed_error(l, W)
    assert lateral_error_from_transformed(eps, W) == pytest.approx(l, rel=0, abs=1e-13 * bound)
    assert transformed_error(lateral_error_from_transformed(eps, W), W) == pytest.approx(eps, rel=0, abs=1e-12)
    # The printed log form of f_tran^{-1} (Section 3.1).
    x = l / W
    np.testing.assert_allclose(eps, 0.5 * np.log((1 + x) / (1 - x)), rtol=1e-12, atol=1e-15)


def test_f_tran_properties() -> None:
    # Section 3.1 properties 1-3 of f_tran: monotone, f(0) = 0, limits +-1.
    x = np.linspace(-30, 30, 2001)
    assert np.all(np.diff(_map(f_tran, x)) >= 0.0)
    assert f_tran(0.0) == 0.0
    assert f_tran(40.0) == 1.0 and f_tran(-40.0) == -1.0
    assert f_tran_inverse(f_tran(0.3)) == pytest.approx(0.3, rel=1e-15)


def test_lateral_error_is_signed_distance_to_line() -> None:
    # Independent truth: |cross(a, b)| / |b| is the distance from a to the line R b.
    rng = np.random.default_rng(0)
    b = rng.normal(size=(50, 2)) * 10
    a = rng.normal(size=(50, 2)) * 10
    b_lateral = lateral_unit_vector(b)
    l = _map(lateral_error, a[:, 0], a[:, 1], b_lateral[:, 0], b_lateral[:, 1])
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    np.testing.assert_allclose(l, cross / np.linalg.norm(b, axis=1), rtol=1e-12, atol=1e-12)
    # Points on the line p_id + lambda b have l = 0 (rounding of ~1e-15 * |a|).
    on_line = rng.uniform(-3, 3, size=(50, 1)) * b
    np.testing.assert_allclose(
        _map(lateral_error, on_line[:, 0], on_line[:, 1], b_lateral[:, 0], b_lateral[:, 1]), 0.0, atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.norm(b_lateral, axis=1), 1.0, rtol=1e-15)


def test_rho_is_derivative_of_eps_wrt_l() -> None:
    # Central difference in l with h = 1e-7 W: truncation ~h^2 eps''' and rounding ~1e-16/h, both
    # below 1e-6 relative for |l| <= 0.9 W.
    W = np.full(7, 0.25)
    l = np.linspace(-0.9, 0.9, 7) * W
    h = 1e-7 * W
    fd = (_map(transformed_error, l + h, W) - _map(transformed_error, l - h, W)) / (2 * h)
    rho = _map(transformation_gain, l, W)
    np.testing.assert_allclose(rho, fd, rtol=1e-6)
    # The printed form 1/2 (1/(W + l) + 1/(W - l)) of eq. (17).
    np.testing.assert_allclose(rho, 0.5 * (1 / (W + l) + 1 / (W - l)), rtol=1e-14)


def test_eps_rate_matches_time_difference_with_c_times_varpi_envelope() -> None:
    # eps(t) = artanh(l(t) / (c varpi(t))) along l(t) = 0.02 sin(t); eq. (17) with envelope
    # c varpi must equal d eps/dt.  Central difference h = 1e-6 s: error < 1e-7 relative.
    c = np.array([0.5, 0.3])
    amplitude = np.array([0.02, -0.01])
    t = 1.3
    h = 1e-6

    def eps_of(s: float) -> np.ndarray:
        varpi = performance_bound(s, REC)
        return np.array(
            [transformed_error(a * math.sin(s), envelope(ci, varpi)) for a, ci in zip(amplitude.tolist(), c.tolist())]
        )

    fd = (eps_of(t + h) - eps_of(t - h)) / (2 * h)
    varpi, varpi_dot = performance_bound(t, REC), performance_bound_rate(t, REC)
    rate = [
        transformed_error_rate(a * math.sin(t), a * math.cos(t), envelope(ci, varpi), varpi, varpi_dot)
        for a, ci in zip(amplitude.tolist(), c.tolist())
    ]
    np.testing.assert_allclose(rate, fd, rtol=1e-7)


def test_sech_squared_accurate_and_no_overflow() -> None:
    x = np.linspace(-20, 20, 401)
    # 1/cosh^2 is accurate to a few ulp here; the two forms agree to 1e-14 relative.
    np.testing.assert_allclose(_map(sech_squared, x), 1.0 / np.cosh(x) ** 2, rtol=1e-14)
    # math.cosh(800) raises OverflowError in plain Python (and is inf compiled); the kernel's
    # exp(-2|x|) form underflows quietly to 0 instead.
    with np.errstate(all="raise"):
        assert all(sech_squared(v) == 0.0 for v in (1e300, -1e300, 800.0))
