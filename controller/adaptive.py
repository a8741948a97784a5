"""Minimum-parameter adaptive laws and the robust terms they feed (eqs. 25, 28, 32, 33, 36).

Every adaptive estimate of the paper has the same form,

    chi_hat_dot = g (e^2 w / (2 xi^2) - h chi_hat),

with w = phi^T phi for an RBF weight-norm estimate (chi_1, chi_4, chi_6, chi_8) and w = 1 for
an error-bound estimate (chi_2, chi_3, chi_5, chi_7, chi_9, chi_10), and enters its control law
as the damping term e chi_hat w / (2 xi^2).  Per follower, scalars.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from controller.errors import ConfigError
from controller.jit import jit

__all__ = ["AdaptiveGains", "AdaptiveRecord", "damping_term", "adaptive_step", "sig"]


class AdaptiveRecord(NamedTuple):
    """One adaptive law as the kernels read it."""

    g: float  #: learning rate g
    h: float  #: leakage h
    two_xi_sq: float  #: 2 xi^2


@dataclass(frozen=True)
class AdaptiveGains:
    """One adaptive law: learning rate g, leakage h, Young's constant xi (all > 0)."""

    g: float
    h: float
    xi: float

    def __post_init__(self) -> None:
        for name in ("g", "h", "xi"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"adaptive gain {name} = {value!r}: must be finite and > 0")

    def record(self) -> AdaptiveRecord:
        return AdaptiveRecord(g=float(self.g), h=float(self.h), two_xi_sq=2.0 * self.xi * self.xi)


@jit
def damping_term(error: float, chi_hat: float, weight: float, gains: AdaptiveRecord) -> float:
    """e chi_hat w / (2 xi^2): the term an adaptive estimate adds to its law."""
    return error * chi_hat * weight / gains.two_xi_sq


@jit
def adaptive_step(error: float, chi_hat: float, weight: float, dt: float, gains: AdaptiveRecord) -> float:
    """chi_hat after one explicit-Euler step of chi_hat_dot = g (e^2 w / (2 xi^2) - h chi_hat)."""
    return chi_hat + dt * (gains.g * (error * error * weight / gains.two_xi_sq - gains.h * chi_hat))


@jit
def sig(x: float, power: float) -> float:
    """sig^r(x) = sign(x) |x|^r (Section 2 notation); sig^r(0) = 0."""
    if x > 0.0:
        return x**power
    if x < 0.0:
        return -((-x) ** power)
    return x * 0.0  # 0 for 0, NaN for NaN
