"""Prescribed-performance transformation of the lateral error (Section 3.1, Step 1, eqs. 14-17).

Follower i must stay near the straight line through its slot ``p_id(t)`` with direction
``b_i = p_i(0) - p_id`` (LFRF, eq. 14).  Its signed distance to that line is

    l_i = (a_i[1] b_i[2] - a_i[2] b_i[1]) / ||b_i|| = b'_i . a_i,       a_i = p_i - p_id     (16)

with the unit normal ``b'_i = [b_i[2], -b_i[1]] / ||b_i||`` of eq. (17).

Bound used (documented departure, see ``docs/controller.md``): eq. (16) first bounds
``|l_i| <= c_i`` and then, "stricter", ``|l_i| <= c_i varpi_i(t)``, but the printed
transformation ``l_i = varpi_i f_tran(eps_i)`` and ``rho_i`` drop ``c_i``.  We use the bound
``c_i varpi_i(t)`` everywhere:

    l_i = c_i varpi_i f_tran(eps_i),   eps_i = f_tran^{-1}(l_i / (c_i varpi_i)),
    rho_i = 1/2 (1/(c_i varpi_i + l_i) + 1/(c_i varpi_i - l_i)),
    eps_dot_i = rho_i (b'_i (p_dot_i - p_dot_id) - l_i varpi_dot_i / varpi_i).            (17)

The ratio ``varpi_dot / varpi`` is unchanged by the constant ``c_i``, so (17) and the
position law (23) keep their printed form with ``varpi_i`` replaced by the envelope
``c_i varpi_i`` only inside ``eps_i`` and ``rho_i``.

The functions here are per follower and take scalars (metres, seconds); only
:func:`lateral_unit_vector`, used once at set-up by :class:`controller.position_error.SlotGeometry`,
works on the (n, 2) array of all b_i.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from controller.errors import ConfigError
from controller.jit import jit

__all__ = [
    "PerformanceBoundParams",
    "PerformanceBoundRecord",
    "performance_bound",
    "performance_bound_rate",
    "envelope",
    "f_tran",
    "f_tran_inverse",
    "sech_squared",
    "lateral_unit_vector",
    "lateral_error",
    "transformed_error",
    "lateral_error_from_transformed",
    "transformation_gain",
    "transformed_error_rate",
]


class PerformanceBoundRecord(NamedTuple):
    """varpi_i(t) as the kernels read it."""

    varpi_0: float
    varpi_inf: float
    kappa: float


@dataclass(frozen=True)
class PerformanceBoundParams:
    """Parameters of the performance function varpi_i(t) (Section 3.1, after eq. 16).

    varpi(t) = (varpi_0 - varpi_inf) exp(-kappa t) + varpi_inf, with 1 > varpi_0 > varpi_inf > 0.

    Attributes:
        varpi_0: varpi_i0, dimensionless; paper value 0.5 (Section 4).
        varpi_inf: varpi_i_inf, dimensionless; paper value 0.05 (Section 4).
        kappa: decay rate kappa_i [1/s].  Not given in the paper; 0.5 1/s (e-folding time
            2 s, i.e. the envelope shrinks over the few seconds the formation takes to form)
            is our choice and a scenario parameter.
    """

    varpi_0: float = 0.5
    varpi_inf: float = 0.05
    kappa: float = 0.5

    def __post_init__(self) -> None:
        values = (self.varpi_0, self.varpi_inf, self.kappa)
        if not all(math.isfinite(v) for v in values):
            raise ConfigError(f"performance bound parameters must be finite, got {values}")
        if not 1.0 > self.varpi_0 > self.varpi_inf > 0.0:
            raise ConfigError(
                "performance bound needs 1 > varpi_0 > varpi_inf > 0 (Section 3.1), got "
                f"varpi_0={self.varpi_0}, varpi_inf={self.varpi_inf}"
            )
        if self.kappa <= 0.0:
            raise ConfigError(f"performance bound decay rate kappa must be > 0, got {self.kappa}")

    def record(self) -> PerformanceBoundRecord:
        return PerformanceBoundRecord(float(self.varpi_0), float(self.varpi_inf), float(self.kappa))


@jit
def performance_bound(t: float, p: PerformanceBoundRecord) -> float:
    """varpi_i(t), dimensionless (Section 3.1); ``t`` [s] since the start of the manoeuvre."""
    return (p.varpi_0 - p.varpi_inf) * math.exp(-p.kappa * t) + p.varpi_inf


@jit
def performance_bound_rate(t: float, p: PerformanceBoundRecord) -> float:
    """d varpi_i / dt [1/s] (negative for every t)."""
    return -p.kappa * (p.varpi_0 - p.varpi_inf) * math.exp(-p.kappa * t)


@jit
def envelope(c: float, varpi: float) -> float:
    """The lateral bound c_i varpi_i(t) [m] used in place of varpi_i (module docstring)."""
    return c * varpi


@jit
def f_tran(eps: float) -> float:
    """f_tran(eps) = (e^eps - e^-eps)/(e^eps + e^-eps) = tanh(eps) (Section 3.1)."""
    return math.tanh(eps)


@jit
def f_tran_inverse(x: float) -> float:
    """f_tran^{-1}(x) = 1/2 ln((1 + x)/(1 - x)) = artanh(x), defined for |x| < 1."""
    return math.atanh(x)


@jit
def sech_squared(x: float) -> float:
    """sech^2(x) = 1/cosh^2(x), the derivative of tanh, without overflow for large |x|.

    Written as 4 u / (1 + u)^2 with u = exp(-2|x|), which underflows quietly to 0 instead of
    letting cosh overflow to inf.
    """
    u = math.exp(-2.0 * abs(x))
    v = 1.0 + u
    return 4.0 * u / (v * v)


def lateral_unit_vector(b: np.ndarray) -> np.ndarray:
    """b'_i = [b_i[2], -b_i[1]] / ||b_i|| (eq. 17), shape (n, 2), unit normal to b_i (set-up).

    Args:
        b: b_i = p_i(0) - p_id in the LFRF (eq. 14), shape (n, 2) [m], nonzero rows.
    """
    b = np.asarray(b, dtype=float)
    norm = np.linalg.norm(b, axis=-1, keepdims=True)
    return np.stack((b[..., 1], -b[..., 0]), axis=-1) / norm


@jit
def lateral_error(e_x: float, e_z: float, b_lateral_x: float, b_lateral_z: float) -> float:
    """l_i = b'_i . a_i (eq. 16) [m] for a_i = e_ip = p_i - p_id [m] and the unit normal b'_i."""
    return e_x * b_lateral_x + e_z * b_lateral_z


@jit
def transformed_error(l: float, bound: float) -> float:
    """eps_i = f_tran^{-1}(l_i / (c_i varpi_i)) (Section 3.1).

    Defined for |l_i| < bound; the position law clips the ratio first and flags it.
    """
    return f_tran_inverse(l / bound)


@jit
def lateral_error_from_transformed(eps: float, bound: float) -> float:
    """l_i = c_i varpi_i f_tran(eps_i), the inverse of :func:`transformed_error` [m]."""
    return bound * f_tran(eps)


@jit
def transformation_gain(l: float, bound: float) -> float:
    """rho_i = 1/2 (1/(W_i + l_i) + 1/(W_i - l_i)) with W_i = c_i varpi_i (eq. 17) [1/m].

    Equal to W_i / (W_i^2 - l_i^2) = d eps_i / d l_i (the chain-rule factor of eq. 17),
    positive inside the envelope.
    """
    return bound / (bound * bound - l * l)


@jit
def transformed_error_rate(l: float, l_dot: float, bound: float, varpi: float, varpi_dot: float) -> float:
    """eps_dot_i = rho_i (l_dot_i - l_i varpi_dot_i / varpi_i) (eq. 17) [1/s].

    ``l_dot_i = b'_i (p_dot_i - p_dot_id)``; the c_i of the envelope cancels in the ratio.
    """
    return transformation_gain(l, bound) * (l_dot - l * varpi_dot / varpi)
