"""Tests of controller.rbf (eq. 10, Section 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.errors import ConfigError
from controller.jit import JIT_ENABLED
from controller.rbf import PAPER_BASIS, RBF_INPUT_NAMES, RBFBasis, RBFRecord, basis_vector, phi_norm_sq

PAPER_RECORD = PAPER_BASIS.record()


def _phi_norm_sq_rows(Z: np.ndarray, rec: RBFRecord = PAPER_RECORD) -> np.ndarray:
    """The scalar phi_norm_sq on each row (V, alpha, gamma, T, delta_e, q) of Z (n, 6)."""
    return np.array([phi_norm_sq(*(float(z) for z in row), rec) for row in Z])


def test_paper_centres_evenly_spaced() -> None:
    c = PAPER_BASIS.centres
    assert c.shape == (10, 6) and len(RBF_INPUT_NAMES) == 6
    np.testing.assert_allclose(c[0], [20, -0.4, -0.4, 0, -1, -0.4], rtol=0, atol=0)
    np.testing.assert_allclose(c[-1], [40, 0.4, 0.4, 120, 1, 0.4], rtol=1e-15)
    # Node k at lower + k/9 (upper - lower): e.g. k = 3 -> V = 26.667, T = 40 N (rounding only).
    np.testing.assert_allclose(
        c[3], [20 + 20 / 3, -0.4 + 0.8 / 3, -0.4 + 0.8 / 3, 40, -1 + 2 / 3, -0.4 + 0.8 / 3], rtol=1e-14
    )
    assert PAPER_BASIS.width == 18.0
    with pytest.raises(ValueError):
        c[0, 0] = 1.0  # read-only


def test_record_layout() -> None:
    rec = PAPER_BASIS.record()
    assert rec.centres.dtype == np.float64 and rec.centres.flags.c_contiguous and rec.centres.shape == (10, 6)
    np.testing.assert_array_equal(rec.centres, PAPER_BASIS.centres)
    assert not np.shares_memory(rec.centres, PAPER_BASIS.centres)  # a private copy
    assert rec.width_squared == 18.0**2


def test_phi_matches_scalar_formula() -> None:
    # Independent truth: eq. (10) written out with math.exp, one node and one follower at a time.
    rng = np.random.default_rng(0)
    lo, hi = np.array(PAPER_BASIS.lower), np.array(PAPER_BASIS.upper)
    Z = lo + rng.uniform(-0.2, 1.2, size=(5, 6)) * (hi - lo)
    phi = basis_vector(Z)
    phi_sq = _phi_norm_sq_rows(Z)
    for i in range(5):
        terms = []
        for k in range(10):
            d2 = sum((Z[i, m] - PAPER_BASIS.centres[k, m]) ** 2 for m in range(6))
            assert phi[i, k] == pytest.approx(math.exp(-d2 / 18.0**2), rel=1e-13, abs=1e-300)
            terms.append(math.exp(-2.0 * d2 / 18.0**2))
        # The kernel against the written-out sum: same formula, own order of operations (1e-13).
        assert phi_sq[i] == pytest.approx(math.fsum(terms), rel=1e-13)
    # phi^T phi equals the squared norm of the vector: exp(-2x) against exp(-x)^2 and a different
    # summation order differ by a few ulp per term of a 10-term sum (1e-14 relative).
    np.testing.assert_allclose(phi_sq, np.sum(phi**2, axis=1), rtol=1e-14)


def test_phi_norm_sq_range() -> None:
    Z = np.array(PAPER_BASIS.centres[[0, 4, 9]])
    s = _phi_norm_sq_rows(Z)
    # At a centre one term is exactly 1; all terms are in (0, 1], so 1 <= phi^T phi <= 10.
    assert np.all(s >= 1.0) and np.all(s <= 10.0)
    # Trim-like input (V 30, alpha 0.03, gamma 0, T 13 N, delta -0.07, q 0): T dominates the
    # distance, node 1 (T = 13.3 N) gives almost all of it.
    trim = phi_norm_sq(30.0, 0.03, 0.0, 13.0, -0.07, 0.0, PAPER_RECORD)
    assert 0.5 < trim < 1.5
    # Far from every centre the terms underflow to 0 (and no NaN appears).
    assert phi_norm_sq(1e6, 0.0, 0.0, 1e6, 0.0, 0.0, PAPER_RECORD) == 0.0


def test_other_basis_sizes() -> None:
    # The kernel loops over however many nodes the record has.
    basis = RBFBasis(n_nodes=3, width=10.0)
    Z = np.array([[25.0, 0.1, -0.1, 50.0, 0.2, 0.0]])
    phi = basis_vector(Z, basis)
    np.testing.assert_allclose(_phi_norm_sq_rows(Z, basis.record()), np.sum(phi**2, axis=1), rtol=1e-14)


def test_shape_and_parameter_errors() -> None:
    with pytest.raises(ConfigError):
        basis_vector(np.zeros((3, 5)))
    with pytest.raises(ConfigError):
        RBFBasis(lower=(0.0,) * 5, upper=(1.0,) * 5).record()  # the kernel takes the 6 inputs of Z
    with pytest.raises(ConfigError):
        RBFBasis(n_nodes=1)
    with pytest.raises(ConfigError):
        RBFBasis(width=0.0)
    with pytest.raises(ConfigError):
        RBFBasis(lower=(0.0, 1.0), upper=(1.0, 0.0))
    custom = RBFBasis(lower=(0.0,), upper=(1.0,), n_nodes=3, width=1.0)
    np.testing.assert_allclose(custom.centres[:, 0], [0.0, 0.5, 1.0])


@pytest.mark.skipif(not JIT_ENABLED, reason="compares the compiled code with its Python source")
def test_compiled_equals_python_source() -> None:
    # The same source; exp may come from another library compiled than in Python, so the two agree
    # to rounding: 1e-13 relative (ten exponentials summed).
    rng = np.random.default_rng(4)
    lo, hi = np.array(PAPER_BASIS.lower), np.array(PAPER_BASIS.upper)
    for row in lo + rng.uniform(-0.2, 1.2, size=(200, 6)) * (hi - lo):
        args = tuple(float(z) for z in row)
        assert phi_norm_sq(*args, PAPER_RECORD) == pytest.approx(phi_norm_sq.py_func(*args, PAPER_RECORD), rel=1e-13)
