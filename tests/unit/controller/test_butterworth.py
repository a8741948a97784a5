"""Tests of controller.butterworth (Section 2.1 BLF, exact ZOH discretisation)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from controller.butterworth import (
    ButterworthParams,
    ButterworthState,
    butterworth_start,
    butterworth_step,
    continuous_state_space,
    discrete_state_space,
)
from controller.errors import ConfigError
from controller.jit import JIT_ENABLED

DT = 0.01


def _filter(params: ButterworthParams, u: np.ndarray, initial: str = "zero", dt: float = DT) -> np.ndarray:
    """y[k] for each input sample u[k] of one scalar signal: the output read before the step."""
    rec = params.record(dt)
    state = butterworth_start(float(u[0])) if initial == "first_sample" else ButterworthState(0.0, 0.0)
    y = np.empty(len(u))
    for k in range(len(u)):
        y[k] = state.y
        state = butterworth_step(state, float(u[k]), rec)
    return y


def _scipy_zoh_response(params: ButterworthParams, u: np.ndarray) -> np.ndarray:
    """Independent truth: scipy's own realisation (tf2ss) + cont2discrete("zoh") + dlsim."""
    w, a = params.cutoff, params.s_coefficient
    ss = signal.tf2ss([w * w], [1.0, a * w, w * w])
    ad, bd, cd, dd, _ = signal.cont2discrete(ss, DT, method="zoh")
    _, y, _ = signal.dlsim((ad, bd, cd, dd, DT), u)
    return y[:, 0]


@pytest.mark.parametrize(
    "params",
    [ButterworthParams(), ButterworthParams(cutoff=6.0), ButterworthParams(cutoff=30.0, s_coefficient=2.0**0.5)],
)
def test_matches_scipy_zoh_dlsim(params: ButterworthParams) -> None:
    # Same discretisation, different realisation and arithmetic order: agreement to rounding,
    # 1e-12 relative to the output scale over 2000 steps of a stable filter.
    rng = np.random.default_rng(0)
    u = np.cumsum(rng.normal(size=2000)) * 0.1 + np.sin(np.arange(2000) * DT * 3)
    y = _filter(params, u)
    truth = _scipy_zoh_response(params, u)
    np.testing.assert_allclose(y, truth, rtol=1e-12, atol=1e-12 * np.abs(truth).max())


def test_discrete_matrices_match_cont2discrete() -> None:
    params = ButterworthParams(cutoff=2.0)
    a, b, c, d = continuous_state_space(params)
    ad_ref, bd_ref, *_ = signal.cont2discrete((a, b, c, d), DT, method="zoh")
    ad, bd = discrete_state_space(params, DT)
    np.testing.assert_allclose(ad, ad_ref, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(bd, bd_ref[:, 0], rtol=1e-14, atol=1e-18)
    rec = params.record(DT)  # the record is the same matrices, entry by entry
    assert (rec.ad00, rec.ad01, rec.ad10, rec.ad11) == tuple(ad.ravel())
    assert (rec.bd0, rec.bd1) == tuple(bd)


def test_step_response_equals_continuous_at_samples() -> None:
    # ZOH is exact for a step: y[k] = y_c(k dt), with the analytic underdamped step response
    # y_c = 1 - exp(-zeta w t)(cos(w_d t) + zeta/sqrt(1-zeta^2) sin(w_d t)), zeta = 0.707.
    # Tolerance 1e-12 absolute (rounding over 1500 steps).
    y = _filter(ButterworthParams(), np.ones(1500))
    t = np.arange(1500) * DT
    zeta = 1.414 / 2
    wd = np.sqrt(1 - zeta**2)
    y_c = 1 - np.exp(-zeta * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    np.testing.assert_allclose(y, y_c, rtol=0, atol=1e-12)
    # Also against scipy.signal.step of the continuous transfer function (its own ODE
    # integration, accurate to ~1e-9 here).
    _, y_s = signal.step(([1.0], [1.0, 1.414, 1.0]), T=t)
    np.testing.assert_allclose(y, y_s, atol=1e-8)
    # Overshoot of a zeta = 0.707 second-order system: exp(-pi zeta/sqrt(1-zeta^2)) = 4.33 %.
    assert y.max() == pytest.approx(1.0433, abs=2e-4)


def test_gain_at_cutoff_and_dc() -> None:
    # |B(j w_c)| = 1/a = 0.7072 with the printed a = 1.414 (exact Butterworth: 1/sqrt(2)).
    _, h = signal.freqs([1.0], [1.0, 1.414, 1.0], worN=[1e-6, 1.0])
    assert abs(h[0]) == pytest.approx(1.0, abs=1e-9)
    assert abs(h[1]) == pytest.approx(1 / 1.414, rel=1e-12)


def test_initialisation_and_no_feed_through() -> None:
    # first_sample starts in steady state: a constant input gives a constant output (to rounding).
    assert butterworth_start(0.03) == ButterworthState(y=0.03, y_rate=0.0)
    for value in (0.03, -0.07):
        out = _filter(ButterworthParams(), np.full(500, value), initial="first_sample")
        np.testing.assert_allclose(out, value, rtol=1e-13)
    # Output at step k does not depend on the input at step k (no feed-through): y[k] is the
    # state's y before the step, fixed by u[0..k-1]; u[k] shows from y[k+1] on.
    y_plus = _filter(ButterworthParams(), np.array([1.0, 5.0, 0.0]))
    y_minus = _filter(ButterworthParams(), np.array([1.0, -5.0, 0.0]))
    assert y_plus[1] == y_minus[1] and y_plus[2] != y_minus[2]


def test_step_is_the_discrete_state_equation() -> None:
    # x[k+1] = Ad x[k] + Bd u[k] against the matrices (same products, numpy's order of the sum may
    # differ: 1e-15 relative).
    params = ButterworthParams(cutoff=4.0, s_coefficient=1.2)
    ad, bd = discrete_state_space(params, 0.02)
    x = np.array([0.7, -1.3])
    new = butterworth_step(ButterworthState(*x), 0.4, params.record(0.02))
    np.testing.assert_allclose([new.y, new.y_rate], ad @ x + bd * 0.4, rtol=1e-15)


def test_params_validation() -> None:
    with pytest.raises(ConfigError):
        ButterworthParams(cutoff=0.0)
    with pytest.raises(ConfigError):
        ButterworthParams(s_coefficient=-1.0)
    with pytest.raises(ConfigError):
        ButterworthParams().record(0.0)
    with pytest.raises(ConfigError):
        discrete_state_space(ButterworthParams(), float("nan"))


@pytest.mark.skipif(not JIT_ENABLED, reason="compares the compiled code with its Python source")
def test_compiled_equals_python_source() -> None:
    # Products and sums only, IEEE arithmetic (no fastmath, so no fused multiply-add): identical bits.
    rec = ButterworthParams(cutoff=5.0).record(DT)
    fast = slow = butterworth_start(0.2)
    for u in np.random.default_rng(1).normal(size=300):
        fast = butterworth_step(fast, float(u), rec)
        slow = butterworth_step.py_func(slow, float(u), rec)
        assert fast == slow
