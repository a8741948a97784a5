"""Tests of controller.position_error (Section 3.1 Step 2, eqs. 19-21, 37).

The per-tick terms are scalar kernels for one follower; the helpers below call them follower by
follower and stack the results into (n,), (n, 2) or (n, 2, 2) arrays.  Both lanes run this file:
compiled, and with NUMBA_DISABLE_JIT=1 (plain Python).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from controller.errors import ConfigError
from controller.position_error import (
    TANH_CRITICAL_POINT,
    GeometryRecord,
    MuMatrix,
    SlotGeometry,
    along_track_error,
    along_track_unit_vector,
    jacobian_determinant,
    jacobian_singular_points,
    position_error_jacobian,
    position_error_term,
    scale_factor,
    scale_factor_shape,
    scale_factor_slope,
)
from controller.prescribed_performance import lateral_error

# Table 1 with the identity assignment of Algorithm 1 (paper-notes.md), leader p_l(0) = [10, 0].
P0 = np.array([[-8.0, -8.0], [-10.0, 4.0], [-12.0, 3.0], [-9.0, 12.0]])
D_IL = np.array([[2.5, -5.0], [2.5, 5.0], [-2.5, 0.0], [-2.5, 10.0]])
B_TABLE1 = P0 - np.array([10.0, 0.0]) - D_IL


# -- the scalar kernels, follower by follower -----------------------------------------------------


def _l1(e: np.ndarray, geo: SlotGeometry) -> np.ndarray:
    """l1_i for e_ip (n, 2), shape (n,)."""
    return np.array([along_track_error(e[i, 0], e[i, 1], geo.b_along[i, 0], geo.b_along[i, 1]) for i in range(geo.n)])


def _f(l1: np.ndarray, geo: SlotGeometry) -> np.ndarray:
    """f_ie(l1_i), shape (n,)."""
    return np.array([scale_factor(l1[i], geo.tau[i], geo.m_l[i]) for i in range(geo.n)])


def _f_grid(l1: np.ndarray, geo: SlotGeometry, i: int = 0) -> np.ndarray:
    """f_ie of follower i on a grid of l1 values."""
    tau, m_l = float(geo.tau[i]), float(geo.m_l[i])
    return np.array([scale_factor(x, tau, m_l) for x in np.asarray(l1, dtype=float).tolist()])


def _S(e: np.ndarray, geo: SlotGeometry) -> np.ndarray:
    """S_ie (n, 2) for e_ip (n, 2)."""
    f = _f(_l1(e, geo), geo)
    return np.array([position_error_term(e[i, 0], e[i, 1], f[i]) for i in range(geo.n)])


def _mu_terms(e: np.ndarray, geo: SlotGeometry) -> list[MuMatrix]:
    l1 = _l1(e, geo)
    f = _f(l1, geo)
    return [
        position_error_jacobian(e[i, 0], e[i, 1], l1[i], geo.b_along[i, 0], geo.b_along[i, 1], geo.tau[i], f[i])
        for i in range(geo.n)
    ]


def _mu(e: np.ndarray, geo: SlotGeometry) -> np.ndarray:
    """mu_i (n, 2, 2), ``mu[i, r, s] = d S_ie[r] / d p_i[s]``."""
    return np.array([[[m.m00, m.m01], [m.m10, m.m11]] for m in _mu_terms(e, geo)])


def _det(e: np.ndarray, geo: SlotGeometry) -> np.ndarray:
    """det mu_i (n,) by :func:`jacobian_determinant`."""
    return np.array([jacobian_determinant(m) for m in _mu_terms(e, geo)])


def _valid_shape(c: float, b_norm: float) -> bool:
    try:
        scale_factor_shape(np.array([c]), np.array([b_norm]))
    except ConfigError:
        return False
    return True


@settings(max_examples=300, deadline=None)
@given(c=st.floats(0.05, 3.0), ratio=st.floats(1.05, 100.0), angle=st.floats(0.0, 2 * np.pi))
def test_scale_factor_properties_1_to_3(c: float, ratio: float, angle: float) -> None:
    b_norm = c * ratio
    assume(_valid_shape(c, b_norm))
    geo = SlotGeometry(b_norm * np.array([[np.cos(angle), np.sin(angle)]]), np.array([c]))
    assert 0.0 < geo.sigma[0] < 1.0 and geo.m_l[0] > 1.0
    np.testing.assert_allclose(geo.tau, geo.m_l - 1.0, rtol=1e-12)
    # Property 1: strictly increasing (f' = tau sech^2 > 0); checked where the grid step of f,
    # tau sech^2(5) 0.01 >= 1e-8 tau, is far above one ulp (|l1| <= 5).
    l1 = np.linspace(-5.0, 5.0, 1001)
    assert np.all(np.diff(_f_grid(l1, geo)) > 0.0)
    # Property 2: 1 < f < 2 m_l - 1, strict in float64 while tau (1 - tanh|l1|) >= tau 4e-9 is
    # above one ulp of f (|l1| <= 10; beyond, tanh rounds to +-1 and f to the bound itself).
    f = _f_grid(np.linspace(-10.0, 10.0, 2001), geo)
    assert np.all(f > 1.0) and np.all(f < 2.0 * geo.m_l[0] - 1.0)
    # Property 3: f(-||b||) / f(c) = c / ||b||, an identity of the printed sigma; the quotient of
    # two O(1..2m) numbers is exact to ~1e-15, 1e-12 relative allows for tau up to ~1e3.
    ratio_f = _f_grid([-b_norm], geo) / _f_grid([c], geo)
    np.testing.assert_allclose(ratio_f, [c / b_norm], rtol=1e-12)


def test_scale_factor_slope_matches_central_difference() -> None:
    # d f_ie / d l1 = tau sech^2(l1); central difference h = 1e-6 m: truncation h^2/6 |f'''|
    # <= 1e-12 * 2 tau and rounding ~ 2 m_l 1e-16 / h ~ 1e-8 for tau ~ 30: 1e-7 absolute.
    geo = SlotGeometry(B_TABLE1, np.full(4, 0.5))
    h = 1e-6
    for i in range(geo.n):
        tau, m_l = float(geo.tau[i]), float(geo.m_l[i])
        for x in np.linspace(-12.0, 3.0, 61).tolist():
            fd = (scale_factor(x + h, tau, m_l) - scale_factor(x - h, tau, m_l)) / (2 * h)
            assert scale_factor_slope(x, tau) == pytest.approx(fd, rel=0, abs=1e-7)


def test_sigma_rejected_outside_unit_interval() -> None:
    with pytest.raises(ConfigError, match="followers 2"):
        SlotGeometry(np.array([[-20.0, 0.0], [-0.4, 0.0]]), np.array([0.5, 0.5]))  # c >= ||b||
    with pytest.raises(ConfigError, match="followers 1"):
        SlotGeometry(np.array([[-0.64, 0.0]]), np.array([0.1]))  # ||b||(1 - tanh||b||) > c(1 + tanh c)
    with pytest.raises(ConfigError):
        SlotGeometry(np.array([[0.0, 0.0]]), np.array([0.5]))
    with pytest.raises(ConfigError):
        SlotGeometry(np.array([[-20.0, 0.0]]), np.array([-0.5]))


def test_geometry_record_holds_the_constants() -> None:
    geo = SlotGeometry(B_TABLE1, np.full(4, 0.5))
    rec = geo.record()
    assert isinstance(rec, GeometryRecord)
    for name in GeometryRecord._fields:
        np.testing.assert_array_equal(getattr(rec, name), getattr(geo, name), err_msg=name)
        assert getattr(rec, name).flags.c_contiguous, name


def test_geometry_at_start_and_at_slot() -> None:
    # At t = 0, e_ip = b_i, so l_i(0) = 0 and l1_i(0) = -||b_i|| (paper-notes.md); b1' = -b/||b||.
    geo = SlotGeometry(B_TABLE1, np.full(4, 0.5))
    np.testing.assert_allclose(geo.b_along, along_track_unit_vector(B_TABLE1), rtol=1e-15)
    np.testing.assert_allclose(geo.b_along, -B_TABLE1 / np.linalg.norm(B_TABLE1, axis=1)[:, None], rtol=1e-15)
    np.testing.assert_allclose(_l1(B_TABLE1, geo), -geo.b_norm, rtol=1e-14)
    l = [lateral_error(B_TABLE1[i, 0], B_TABLE1[i, 1], geo.b_lateral[i, 0], geo.b_lateral[i, 1]) for i in range(4)]
    np.testing.assert_allclose(l, 0.0, atol=1e-13)
    # Magnitudes quoted in paper-notes.md: tau ~ 22-30, f_ie(0) ~ 1.
    assert np.all((geo.tau > 22.0) & (geo.tau < 30.2))
    np.testing.assert_allclose(_f(-geo.b_norm, geo), 1.0, atol=1e-12)


def test_mu_matches_finite_difference_jacobian() -> None:
    # Independent truth: central differences of S_ie(p) with p_id fixed, h = 1e-6 m.  Truncation
    # h^2/6 |S'''| <= 1e-12 * 6 tau ~ 2e-10, rounding |S| 1e-16 / h ~ 1e-9 for |S| ~ 20: 1e-7
    # absolute on entries of size 1..60 is safe.
    rng = np.random.default_rng(1)
    geo = SlotGeometry(B_TABLE1, np.full(4, 0.5))
    for _ in range(20):
        e = rng.normal(size=(4, 2)) * rng.choice([0.3, 3.0, 15.0])
        mu = _mu(e, geo)
        h = 1e-6
        fd = np.empty_like(mu)
        for s in range(2):
            de = np.zeros(2)
            de[s] = h
            fd[:, :, s] = (_S(e + de, geo) - _S(e - de, geo)) / (2 * h)
        np.testing.assert_allclose(mu, fd, rtol=0, atol=1e-7)
        # Outer-product order: mu - f I = tau sech^2(l1) e b1'^T (rank one, column space = e).
        det = _det(e, geo)
        np.testing.assert_allclose(det, np.linalg.det(mu), rtol=1e-10, atol=1e-10)
        # The matrix determinant lemma of the module docstring: det mu = f (f + tau sech^2(l1) l1).
        l1 = _l1(e, geo)
        f = _f(l1, geo)
        slope = np.array([scale_factor_slope(l1[i], geo.tau[i]) for i in range(4)])
        np.testing.assert_allclose(det, f * (f + slope * l1), rtol=1e-10, atol=1e-10)


def test_mu_is_singular_on_the_approach_line_for_table1() -> None:
    # Finding (module docstring): det mu = 0 where 1 + tau (1 + tanh l1 + l1 sech^2 l1) = 0.
    geo = SlotGeometry(B_TABLE1, np.full(4, 0.5))
    roots = jacobian_singular_points(geo)
    assert np.all((roots[:, 0] > -2.82) & (roots[:, 0] < -2.60))
    assert np.all((roots[:, 1] > -0.70) & (roots[:, 1] < -0.67))
    for k in range(2):
        e = roots[:, k, None] * geo.b_along
        # det changes sign through the root: evaluate 1e-6 m either side.
        before = _det(e - 1e-6 * geo.b_along, geo)
        after = _det(e + 1e-6 * geo.b_along, geo)
        assert np.all(before * after < 0.0)
    # The more negative root is a local minimum of |S_ie| along the line (spurious equilibrium):
    l1 = roots[:, 0]
    for delta in (-0.05, 0.05):
        e_near = (l1 + delta)[:, None] * geo.b_along
        e_root = l1[:, None] * geo.b_along
        assert np.all(np.linalg.norm(_S(e_near, geo), axis=1) > np.linalg.norm(_S(e_root, geo), axis=1))
    # Minimum of h(x) = 1 + tanh x + x sech^2 x at x tanh x = 1.
    assert TANH_CRITICAL_POINT * np.tanh(TANH_CRITICAL_POINT) == pytest.approx(1.0, rel=1e-14)


def test_no_singular_points_when_tau_below_threshold() -> None:
    # tau <= 5.008 leaves det mu > 0 everywhere: b = 3 m, c = 0.5 m gives tau ~ 3.5.
    geo = SlotGeometry(np.array([[-3.0, 0.0]]), np.array([0.5]))
    assert geo.tau[0] < 5.0
    assert np.all(np.isnan(jacobian_singular_points(geo)))
    l1 = np.linspace(-10, 3, 2001)
    e = l1[:, None] * np.array([[1.0, 0.0]])
    dets = [_det(e[k : k + 1], geo)[0] for k in range(0, 2001, 50)]
    assert min(dets) > 0.0
