"""The position error term S_ie and its Jacobian mu_i (Section 3.1, Step 2, eqs. 19-21, 37).

Notation (LFRF and inertial axes are parallel, so differences of positions agree in both):

* ``b_i = p_i(0) - p_id`` (eq. 14), fixed at t = 0 by Algorithm 1; ``B_i = ||b_i||``.
* ``b1_i = [b_i[2], -b_i[1]]`` (after eq. 19) is b_i turned by -90 deg, and
  ``b1'_i = [b1_i[2], -b1_i[1]] / ||b1_i|| = -b_i / B_i`` (after eq. 21), the unit vector from
  the start towards the slot.
* ``l1_i = (a_i[1] b1_i[2] - a_i[2] b1_i[1]) / ||b1_i|| = b1'_i . e_ip`` (after eq. 19): the
  signed along-track error, ``l1_i(0) = -B_i``, 0 abeam the slot, > 0 past it.
* ``f_ie(l1) = tau_i tanh(l1) + m_li`` (eq. 20) with
  ``sigma_i = (c_i - B_i) / (B_i tanh(-B_i) - c_i tanh(c_i))``, ``m_li = 1/(1 - sigma_i)``,
  ``tau_i = m_li sigma_i = m_li - 1``.
* ``S_ie = f_ie(l1_i) e_ip`` (eq. 19) and ``dS_ie/dt = mu_i (p_dot_i - p_dot_id)`` with

      mu_i = tau_i / cosh^2(l1_i) * e_ip b1'_i^T + f_ie(l1_i) I            (21), (37)

  i.e. the outer product has ``e_ip`` (column) on the left and ``b1'_i`` (row) on the right:
  d f_ie / dt = f_ie'(l1) (b1'_i . e_dot) multiplies the vector e_ip.  (Eq. (23) prints the
  product the other way round, ``b1'_i e_ip``; (37) and the derivation fix the order.)

Finding (checked in the tests): ``det mu_i = f_ie (f_ie + tau_i sech^2(l1_i) l1_i)``.  The
second factor is ``d(f_ie(l1) l1)/d l1 = 1 + tau_i (1 + tanh l1 + l1 sech^2 l1)``, whose
minimum over l1 is ``1 - 0.19968 tau_i`` at ``l1 = -1.19968`` (where ``l1 tanh l1 = 1``).
Hence for ``tau_i > 5.008`` (with c_i = 0.5 m: every ||b_i|| > 4.15 m; Table 1 has
tau_i = 22-30) mu_i is singular on two values of l1 < 0 and
``V_Sie = |S_ie|^2 / 2`` has a spurious local minimum on the approach line, at about
l1 = -2.6 to -2.8 m for Table 1 (see :func:`jacobian_singular_points`).

:class:`SlotGeometry` and :func:`jacobian_singular_points` work at set-up on all followers' arrays;
the per-tick terms are per follower and take scalars.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

from controller.errors import ConfigError
from controller.jit import jit
from controller.prescribed_performance import lateral_unit_vector, sech_squared

__all__ = [
    "SlotGeometry",
    "GeometryRecord",
    "MuMatrix",
    "scale_factor_shape",
    "along_track_unit_vector",
    "along_track_error",
    "scale_factor",
    "scale_factor_slope",
    "position_error_term",
    "position_error_jacobian",
    "jacobian_determinant",
    "jacobian_singular_points",
    "TANH_CRITICAL_POINT",
]

# Minimiser of h(x) = 1 + tanh x + x sech^2 x, i.e. the root of x tanh x = 1 on x < 0.
TANH_CRITICAL_POINT: float = -1.199678640257734


class GeometryRecord(NamedTuple):
    """The constants of Section 3.1 for every follower, as the kernels read them (row i = follower i)."""

    b_lateral: np.ndarray  #: b'_i (n, 2), eq. (17)
    b_along: np.ndarray  #: b1'_i = -b_i / ||b_i|| (n, 2), eq. (21)
    b_norm: np.ndarray  #: ||b_i|| (n,) [m]
    c: np.ndarray  #: c_i (n,) [m]
    tau: np.ndarray  #: tau_i (n,), eq. (20)
    m_l: np.ndarray  #: m_li (n,), eq. (20)


class MuMatrix(NamedTuple):
    """mu_i (2 x 2): ``m_rs = d S_ie[r] / d p_i[s]``."""

    m00: float
    m01: float
    m10: float
    m11: float


def _followers(mask: np.ndarray) -> str:
    return ", ".join(str(i + 1) for i in np.flatnonzero(mask))


def scale_factor_shape(c: np.ndarray, b_norm: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sigma_i, m_li, tau_i) of eq. (20), each shape (n,), dimensionless.

    Args:
        c: c_i, the radius of arc A_iB_i [m], shape (n,), 0 < c_i < ||b_i||.
        b_norm: ||b_i|| [m], shape (n,).

    Raises:
        ConfigError: if sigma_i is not in (0, 1) (then f_ie loses properties 1-3), naming the
            followers (1-based).  That happens when c_i >= ||b_i|| or when ||b_i|| is so small
            that ||b_i|| (1 - tanh ||b_i||) >= c_i (1 + tanh c_i).
    """
    c = np.asarray(c, dtype=float)
    b_norm = np.asarray(b_norm, dtype=float)
    sigma = (c - b_norm) / (b_norm * np.tanh(-b_norm) - c * np.tanh(c))
    bad = ~((sigma > 0.0) & (sigma < 1.0))
    if np.any(bad):
        raise ConfigError(
            f"sigma_i of eq. (20) must lie in (0, 1); followers {_followers(bad)} have "
            f"sigma = {sigma[bad].tolist()} (c = {c[bad].tolist()} m, ||b|| = {b_norm[bad].tolist()} m)"
        )
    m_l = 1.0 / (1.0 - sigma)
    return sigma, m_l, m_l * sigma


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class SlotGeometry:
    """Per-follower constants of Section 3.1, fixed at t = 0 by Algorithm 1.

    Attributes:
        b: b_i = p_i(0) - p_id in the LFRF (eq. 14), shape (n, 2) [m].
        c: c_i, 0 < c_i < eps_bar_i / 2 (Section 2.3), shape (n,) [m].

    Derived (read-only arrays): ``b_norm`` ||b_i|| (n,); ``b_lateral`` b'_i (n, 2) (eq. 17);
    ``b_along`` b1'_i = -b_i/||b_i|| (n, 2) (eq. 21); ``sigma``, ``m_l``, ``tau`` (n,) (eq. 20).

    Raises:
        ConfigError: on wrong shapes, non-finite values, b_i = 0, c_i <= 0, or sigma_i not in
            (0, 1) (see :func:`scale_factor_shape`), naming the followers (1-based).
    """

    b: np.ndarray
    c: np.ndarray
    b_norm: np.ndarray = field(init=False, repr=False, compare=False)
    b_lateral: np.ndarray = field(init=False, repr=False, compare=False)
    b_along: np.ndarray = field(init=False, repr=False, compare=False)
    sigma: np.ndarray = field(init=False, repr=False, compare=False)
    m_l: np.ndarray = field(init=False, repr=False, compare=False)
    tau: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        b = np.asarray(self.b, dtype=float)
        c = np.asarray(self.c, dtype=float)
        if b.ndim != 2 or b.shape[1] != 2:
            raise ConfigError(f"b must have shape (n, 2), got {b.shape}")
        if c.shape != (b.shape[0],):
            raise ConfigError(f"c must have shape ({b.shape[0]},), got {c.shape}")
        if not (np.all(np.isfinite(b)) and np.all(np.isfinite(c))):
            raise ConfigError("b and c must be finite")
        b_norm = np.linalg.norm(b, axis=1)
        if np.any(b_norm == 0.0):
            raise ConfigError(f"followers {_followers(b_norm == 0.0)} start on their slot (b_i = 0)")
        if np.any(c <= 0.0):
            raise ConfigError(f"c_i must be > 0; followers {_followers(c <= 0.0)} have {c[c <= 0.0].tolist()}")
        sigma, m_l, tau = scale_factor_shape(c, b_norm)
        for name, value in (
            ("b", b),
            ("c", c),
            ("b_norm", b_norm),
            ("b_lateral", lateral_unit_vector(b)),
            ("b_along", -b / b_norm[:, None]),
            ("sigma", sigma),
            ("m_l", m_l),
            ("tau", tau),
        ):
            object.__setattr__(self, name, _readonly(value))

    @property
    def n(self) -> int:
        """Number of followers."""
        return self.b.shape[0]

    def record(self) -> GeometryRecord:
        """The per-follower constants as the kernels read them (C-contiguous copies)."""
        return GeometryRecord(
            b_lateral=np.ascontiguousarray(self.b_lateral),
            b_along=np.ascontiguousarray(self.b_along),
            b_norm=np.ascontiguousarray(self.b_norm),
            c=np.ascontiguousarray(self.c),
            tau=np.ascontiguousarray(self.tau),
            m_l=np.ascontiguousarray(self.m_l),
        )


def along_track_unit_vector(b: np.ndarray) -> np.ndarray:
    """b1'_i = [b1_i[2], -b1_i[1]] / ||b1_i|| = -b_i / ||b_i|| (after eq. 21), shape (n, 2) (set-up)."""
    b = np.asarray(b, dtype=float)
    b1 = np.stack((b[:, 1], -b[:, 0]), axis=1)
    return np.stack((b1[:, 1], -b1[:, 0]), axis=1) / np.linalg.norm(b1, axis=1, keepdims=True)


@jit
def along_track_error(e_x: float, e_z: float, b_along_x: float, b_along_z: float) -> float:
    """l1_i = b1'_i . e_ip (after eq. 19) [m]; l1_i(0) = -||b_i||."""
    return e_x * b_along_x + e_z * b_along_z


@jit
def scale_factor(l1: float, tau: float, m_l: float) -> float:
    """f_ie(l1_i) = tau_i tanh(l1_i) + m_li (eq. 20), in (1, 2 m_li - 1)."""
    return tau * math.tanh(l1) + m_l


@jit
def scale_factor_slope(l1: float, tau: float) -> float:
    """d f_ie / d l1 = tau_i / cosh^2(l1_i) [1/m]."""
    return tau * sech_squared(l1)


@jit
def position_error_term(e_x: float, e_z: float, f_ie: float) -> tuple[float, float]:
    """S_ie = f_ie(l1_i) e_ip (eq. 19) [m], as (x, z)."""
    return f_ie * e_x, f_ie * e_z


@jit
def position_error_jacobian(
    e_x: float, e_z: float, l1: float, b_along_x: float, b_along_z: float, tau: float, f_ie: float
) -> MuMatrix:
    """mu_i = tau_i sech^2(l1_i) e_ip b1'_i^T + f_ie(l1_i) I (eqs. 21, 37), so that
    dS_ie/dt = mu_i (p_dot_i - p_dot_id)."""
    slope = scale_factor_slope(l1, tau)
    return MuMatrix(
        slope * e_x * b_along_x + f_ie, slope * e_x * b_along_z, slope * e_z * b_along_x, slope * e_z * b_along_z + f_ie
    )


@jit
def jacobian_determinant(mu: MuMatrix) -> float:
    """det mu_i; by the matrix determinant lemma f_ie (f_ie + tau_i sech^2(l1_i) l1_i)."""
    return mu.m00 * mu.m11 - mu.m01 * mu.m10


def jacobian_singular_points(geometry: SlotGeometry) -> np.ndarray:
    """The along-track errors l1 < 0 at which mu_i is singular, shape (n, 2) [m], NaN if none.

    They solve ``1 + tau_i (1 + tanh l1 + l1 sech^2 l1) = 0``; two roots exist iff
    ``tau_i > 5.008``.  Column 0 (the more negative root) is a strict local minimum of
    ``V_Sie`` on the approach line (a spurious equilibrium of any law that makes V_Sie
    decrease), column 1 is the saddle behind it.  Diagnostic only (scipy brentq per follower).
    """
    out = np.full((geometry.n, 2), np.nan)

    for i, tau in enumerate(geometry.tau):

        def g(x: float, tau: float = float(tau)) -> float:
            return 1.0 + tau * (1.0 + math.tanh(x) + x * sech_squared(x))

        if g(TANH_CRITICAL_POINT) >= 0.0:
            continue
        lo = TANH_CRITICAL_POINT
        while g(lo) < 0.0:
            lo *= 2.0
        out[i, 0] = brentq(g, lo, TANH_CRITICAL_POINT, xtol=1e-14)
        out[i, 1] = brentq(g, TANH_CRITICAL_POINT, 0.0, xtol=1e-14)
    return out
