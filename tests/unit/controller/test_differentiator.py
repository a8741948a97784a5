"""Tests of controller.differentiator (URED of Cruz-Zavala, Moreno & Fridman 2011, implicit Euler).

The functions are scalar and per follower; these tests drive them sample by sample from Python (in
the JIT lane each call runs the compiled code, with NUMBA_DISABLE_JIT=1 the same source as Python).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controller.differentiator import (
    LINEAR,
    URED,
    DifferentiatorParams,
    DifferentiatorState,
    differentiator_output,
    differentiator_start,
    differentiator_step,
    implicit_sign_root,
)
from controller.errors import ConfigError
from controller.jit import JIT_ENABLED

DT = 0.01
T = np.arange(0.0, 10.0, DT) + DT  # sample instants t_1 .. t_N (the first step lands at t_1)


def _run_signal(params: DifferentiatorParams, samples: np.ndarray, initial: str = "zero", dt: float = DT) -> np.ndarray:
    """The derivative estimate after each sample of one scalar signal.

    initial "zero": z1 = z2 = 0 one step before the first sample (the paper); "first_sample":
    z1 = first sample, z2 = 0, so the first output is 0 (clipped) and stepping starts at the second.
    """
    rec = params.record(dt)
    out = np.empty(len(samples))
    if initial == "first_sample":
        state = differentiator_start(float(samples[0]))
        out[0] = differentiator_output(state, rec)
        start = 1
    else:
        state = DifferentiatorState(0.0, 0.0)
        start = 0
    for k in range(start, len(samples)):
        state = differentiator_step(state, float(samples[k]), rec)
        out[k] = differentiator_output(state, rec)
    return out


def _run(params: DifferentiatorParams, samples: np.ndarray, initial: str = "zero") -> np.ndarray:
    """:func:`_run_signal` on every column of samples (N, m) -> (N, m)."""
    return np.stack([_run_signal(params, samples[:, j], initial) for j in range(samples.shape[1])], axis=1)


def _settling_time(err: np.ndarray, tol: float) -> float:
    """First sample time after which |err| stays <= tol (per column, max over columns)."""
    err = np.atleast_2d(err.T).T
    out = 0.0
    for j in range(err.shape[1]):
        bad = np.flatnonzero(err[:, j] > tol)
        if bad.size:
            out = max(out, T[bad[-1] + 1] if bad[-1] + 1 < T.size else np.inf)
    return out


@settings(max_examples=300, deadline=None)
@given(
    w=st.floats(-1e8, 1e8),
    coefs=st.tuples(*(st.floats(0.0, 1e3) for _ in range(4))),
    a2=st.floats(1e-3, 1e3),
)
def test_implicit_sign_root_solves_its_equation(w: float, coefs: tuple, a2: float) -> None:
    a0, a1, a3, a4 = coefs
    e = implicit_sign_root(w, a0, a1, a2, a3, a4)
    if abs(w) <= a0:
        assert e == 0.0
        return
    if e == 0.0:  # |e| = s^2 underflowed (|w| - a0 below ~1e-150): the residual is that tiny |w|
        assert abs(w) - a0 < 1e-150
        return
    assert np.sign(e) == np.sign(w)
    x = abs(e)
    lhs = a2 * x + a0 + a1 * x**0.5 + a3 * x**1.5 + a4 * x**2
    # Residual relative to the size of the terms (Newton to 1e-15 in s = |e|^(1/2)).
    assert lhs == pytest.approx(abs(w), rel=1e-10, abs=1e-12)


def test_implicit_sign_root_closed_forms() -> None:
    # Linear case (a1 = a3 = a4 = 0): e = sign(w) (|w| - a0) / a2, to rounding (e = s^2 with
    # s = sqrt(2) rounded); NaN gives 0 (the "inactive" branch), as the array version did.
    assert implicit_sign_root(5.0, 1.0, 0.0, 2.0, 0.0, 0.0) == pytest.approx(2.0, rel=1e-15)
    assert implicit_sign_root(-5.0, 1.0, 0.0, 2.0, 0.0, 0.0) == pytest.approx(-2.0, rel=1e-15)
    assert implicit_sign_root(0.5, 1.0, 3.0, 2.0, 4.0, 5.0) == 0.0
    assert implicit_sign_root(math.nan, 1.0, 3.0, 2.0, 4.0, 5.0) == 0.0
    # Quadratic in s: s^2 + s - 6 = 0 -> s = 2, e = 4 (to Newton's 1e-15 stopping rule).
    assert implicit_sign_root(6.0, 0.0, 1.0, 1.0, 0.0, 0.0) == pytest.approx(4.0, rel=1e-14)


@pytest.mark.parametrize(
    ("name", "f", "fdot", "lipschitz"),
    [
        ("sin", lambda t: np.sin(t), lambda t: np.cos(t), 1.0),
        ("offset cos", lambda t: 3.0 + np.cos(t), lambda t: -np.sin(t), 1.0),
        ("ramp+sin", lambda t: 2.0 * t + np.sin(t), lambda t: 2.0 + np.cos(t), 1.0),
        ("fast sin", lambda t: 0.5 * np.sin(4 * t), lambda t: 2.0 * np.cos(4 * t), 8.0),
    ],
)
def test_ured_tracks_known_derivatives(name: str, f, fdot, lipschitz: float) -> None:
    # Default gains (L = 10 >= max|f''| of every signal here), zero initial state, dt = 0.01 s.
    # Claims: |z2 - f'| <= 0.05 after 1.5 s (measured 0.11-1.2 s), and after 3 s the error is
    # the backward-difference error of the samples, <= h/2 max|f''| + h^2/6 max|f'''| (+1e-9),
    # because the implicit step then holds z1 = f exactly.
    out = _run_signal(DifferentiatorParams(), f(T))
    err = np.abs(out - fdot(T))
    assert _settling_time(err, 0.05) <= 1.5, name
    late = T >= 3.0
    bound = DT / 2 * lipschitz + DT**2 / 6 * 4 * lipschitz + 1e-9
    assert err[late].max() <= bound, name
    backward = np.diff(f(T)) / DT
    np.testing.assert_allclose(out[1:][late[1:]], backward[late[1:]], rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    ("bandwidth", "bound"),
    [(20.0, 0.11), (50.0, 0.046)],
)
def test_linear_kind_tracks_with_phase_lag(bandwidth: float, bound: float) -> None:
    # Linear observer, zeta = 1: on sin(t) the derivative lags by about 2 zeta / omega (+ h/2 from
    # implicit Euler): measured 0.105 (omega 20) and 0.045 (omega 50) after 3 s; on a ramp it is
    # exact in steady state (type-2 loop).
    params = DifferentiatorParams(kind="linear", bandwidth=bandwidth)
    out = _run_signal(params, np.sin(T))
    assert np.abs(out - np.cos(T))[T >= 3.0].max() < bound
    out = _run_signal(params, 2.0 * T)
    np.testing.assert_allclose(out[T >= 3.0], 2.0, rtol=0, atol=1e-9)


def test_fixed_time_convergence_uniform_in_initial_error() -> None:
    # f = offset + sin t, zero initial state.  With mu2 = 0.5 (URED) the time to reach |z2 - f'| <=
    # 0.01 stays below 2.0 s for offsets 1 .. 1e6 (measured 0.52-1.80 s); with mu2 = 0 (Levant's
    # RED) it grows with the offset (17 s at 1e3, measured) - the point of the fixed-time design.
    offsets = np.array([1.0, 10.0, 1e2, 1e3, 1e4, 1e6])
    samples = offsets[None, :] + np.sin(T)[:, None]
    err = np.abs(_run(DifferentiatorParams(), samples) - np.cos(T)[:, None])
    assert _settling_time(err, 0.01) <= 2.0
    err_red = np.abs(_run(DifferentiatorParams(mu2=0.0), samples[:, 3:4]) - np.cos(T)[:, None])
    assert _settling_time(err_red, 0.01) > 9.0


def test_first_sample_initialisation_removes_peaking() -> None:
    # Zero initial state on f = 30 + sin t sees a 30-unit step: the estimate peaks (|z2| ~ 1e2..1e3);
    # starting at the first sample, |z2| stays below 1.2 (measured 1.116: z2(0) = 0 while f'(0) = 1,
    # a 12 % overshoot while it catches up).
    samples = 30.0 + np.sin(T)
    zero = _run_signal(DifferentiatorParams(), samples)
    first = _run_signal(DifferentiatorParams(), samples, initial="first_sample")
    assert np.abs(zero).max() > 100.0
    assert np.abs(first).max() < 1.2
    assert first[0] == 0.0
    assert differentiator_start(3.5) == DifferentiatorState(value=3.5, derivative=0.0)


def test_noise_is_attenuated_relative_to_finite_differences() -> None:
    # Uniform noise of amplitude eta = 1e-2 on sin t: the backward difference errs by up to
    # 2 eta / h ~ 2; the URED (L = 2) stays within 1.5 sqrt(L eta) = 0.21 (measured 0.19), the
    # O(sqrt(L eta)) accuracy of robust exact differentiators.
    rng = np.random.default_rng(1)
    eta = 1e-2
    f = np.sin(T) + rng.uniform(-eta, eta, T.size)
    out = _run_signal(DifferentiatorParams(lipschitz=2.0), f, initial="first_sample")
    late = T >= 5.0
    assert np.abs(out - np.cos(T))[late].max() < 1.5 * np.sqrt(2.0 * eta)
    assert np.abs(np.diff(f) / DT - np.cos(T[1:]))[late[1:]].max() > 1.5


def test_unconditionally_stable_at_large_step() -> None:
    # Explicit Euler of the |e|^(3/2), |e|^2 terms diverges for large errors; the implicit step
    # stays bounded at dt = 0.1 s with L = 1e3 and a 1e4 offset.
    t = np.arange(1, 301) * 0.1
    out = _run_signal(DifferentiatorParams(lipschitz=1e3), 1e4 + np.sin(t), dt=0.1)
    assert np.all(np.isfinite(out))
    assert np.abs(out[t > 10.0] - np.cos(t[t > 10.0])).max() < 0.1 / 2 * 1.0 + 1e-3


def test_step_is_the_implicit_euler_formula() -> None:
    # One linear step by hand: w = z1 + h z2 - f, e = w / (1 + h k1 + h^2 k2), z1+ = f + e,
    # z2+ = (z1+ - z1)/h + k1 e (same operations, so equal to rounding of the same expression).
    params = DifferentiatorParams(kind="linear", bandwidth=7.0, damping=0.8)
    rec = params.record(DT)
    z1, z2, f = 1.25, -0.5, 1.3
    w = z1 + DT * z2 - f
    e = w / (1.0 + DT * params.k1 + DT * DT * params.k2)
    new = differentiator_step(DifferentiatorState(z1, z2), f, rec)
    assert new == DifferentiatorState(f + e, (f + e - z1) / DT + params.k1 * e)


def test_record_constants() -> None:
    ured = DifferentiatorParams(lipschitz=4.0, mu1=1.5, mu2=0.25).record(0.02)
    assert (ured.kind, ured.has_limit, ured.limit, ured.dt) == (URED, 0, 0.0, 0.02)
    assert (ured.k1, ured.k2) == (3.0, 8.8)
    h, k1, k2 = 0.02, 3.0, 8.8
    assert ured.a0 == 0.5 * h * h * k2 * 1.5**2 and ured.a1 == h * k1 * 1.5
    assert ured.a2 == 1.0 + 2.0 * h * h * k2 * 1.5 * 0.25 and ured.a3 == h * k1 * 0.25
    assert ured.a4 == 1.5 * h * h * k2 * 0.25**2
    lin = DifferentiatorParams(kind="linear", bandwidth=10.0, damping=0.5, derivative_limit=3.0).record(0.01)
    assert (lin.kind, lin.has_limit, lin.limit, lin.k1, lin.k2) == (LINEAR, 1, 3.0, 10.0, 100.0)
    assert lin.linear_denominator == 1.0 + 0.01 * 10.0 + 0.01 * 0.01 * 100.0


def test_derivative_limit_and_validation() -> None:
    out = _run_signal(DifferentiatorParams(derivative_limit=5.0), 30.0 + np.sin(T))
    assert np.abs(out).max() == 5.0
    rec = DifferentiatorParams(derivative_limit=5.0).record(DT)
    assert differentiator_output(DifferentiatorState(0.0, -7.0), rec) == -5.0
    assert math.isnan(differentiator_output(DifferentiatorState(0.0, math.nan), rec))  # NaN is not hidden
    for kwargs in (
        dict(kind="levant"),
        dict(lipschitz=0.0),
        dict(mu2=-1.0),
        dict(bandwidth=0.0),
        dict(derivative_limit=0.0),
    ):
        with pytest.raises(ConfigError):
            DifferentiatorParams(**kwargs)
    for dt in (0.0, -0.01, math.inf, math.nan):
        with pytest.raises(ConfigError):
            DifferentiatorParams().record(dt)


@pytest.mark.skipif(not JIT_ENABLED, reason="compares the compiled code with its Python source")
def test_compiled_equals_python_source() -> None:
    # The same source; pow may come from another library compiled than in Python, so the two agree
    # to rounding: 1e-12 relative (a Newton solve and an Euler step per sample, 300 samples).
    rng = np.random.default_rng(3)
    for params in (DifferentiatorParams(), DifferentiatorParams(kind="linear", derivative_limit=0.3)):
        rec = params.record(DT)
        fast = slow = DifferentiatorState(0.0, 0.0)
        for f in 5.0 + np.cumsum(rng.normal(size=300)) * 0.05:
            fast = differentiator_step(fast, float(f), rec)
            slow = differentiator_step.py_func(slow, float(f), rec)
            np.testing.assert_allclose(fast, slow, rtol=1e-12, atol=1e-300)
            expected = differentiator_output.py_func(slow, rec)
            assert differentiator_output(fast, rec) == pytest.approx(expected, rel=1e-12)
