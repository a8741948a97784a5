"""Velocity subsystem: the desired thrust (25) and its adaptive laws.

    e_i2 = V_i - V_bar_i                                                                   (24)
    nu   = -f_i1 - k21 e_i2 - k22 sig^r(e_i2) - e_i2 chi_1 phi^T phi/(2 xi_2^2)
           - e_i2 chi_2/(2 xi_3^2) + V_bar_dot_o
    T_bar_i = g_iV^{-1} nu - zeta_i1                                                        (25)

with the nominal drift f_i1 = -D/m - g sin(gamma) added (``controller.nominal_model``; the
printed (25) leaves f_i1 to the RBF, whose minimum-parameter form cannot cancel it: without it
the steady speed error is (D/m)/k21, about 1 m/s at trim).  Thrust then follows T_bar through
the input channel of :mod:`controller.saturation` (or a comparison variant).  Per follower,
scalars.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from controller.adaptive import AdaptiveGains, AdaptiveRecord, adaptive_step, damping_term, sig
from controller.errors import ConfigError
from controller.jit import jit
from controller.saturation import ThrustDynamicsParams

__all__ = [
    "VelocityLoopParams",
    "VelocityLoopRecord",
    "VelocityAdaptation",
    "desired_thrust",
    "step_velocity_adaptation",
]


class VelocityLoopRecord(NamedTuple):
    k21: float
    k22: float
    chi1: AdaptiveRecord
    chi2: AdaptiveRecord


class VelocityAdaptation(NamedTuple):
    """The velocity loop's adaptive estimates of one follower."""

    chi_hat_1: float  #: RBF weight-norm estimate
    chi_hat_2: float  #: error-bound estimate


@dataclass(frozen=True)
class VelocityLoopParams:
    """Gains of (25) and the thrust dynamic system (26)-(28).

    Defaults: k_i2 = [k21, k22] = [1, 0.5], g_i21 = 2, g_i22 = 0.7, h_i21 = 0.05, h_i22 = 0.01
    (Section 4); xi_2 = xi_3 = 1 (not given).
    """

    k21: float = 1.0
    k22: float = 0.5
    chi1: AdaptiveGains = AdaptiveGains(g=2.0, h=0.05, xi=1.0)
    chi2: AdaptiveGains = AdaptiveGains(g=0.7, h=0.01, xi=1.0)
    thrust: ThrustDynamicsParams = field(default_factory=ThrustDynamicsParams)

    def __post_init__(self) -> None:
        for name in ("k21", "k22"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"velocity loop {name} = {value!r}: must be finite and >= 0")

    def record(self) -> VelocityLoopRecord:
        return VelocityLoopRecord(
            k21=float(self.k21), k22=float(self.k22), chi1=self.chi1.record(), chi2=self.chi2.record()
        )


@jit
def desired_thrust(
    e2: float,
    drift: float,
    gain: float,
    speed_command_rate: float,
    phi_sq: float,
    adaptation: VelocityAdaptation,
    p: VelocityLoopRecord,
    r: float,
) -> float:
    """g_iV^{-1} nu of (25) [N]: the thrust the law wants (T_bar_i + zeta_i1).

    Args:
        e2: e_i2 = V - V_bar [m/s]; drift: nominal f_i1 [m/s^2]; gain: g_iV = cos(alpha)/m [1/kg];
        speed_command_rate: differentiator estimate of V_bar_dot [m/s^2];
        phi_sq: phi^T phi of the RBF basis; r: exponent of sig.
    """
    nu = (
        -drift
        - p.k21 * e2
        - p.k22 * sig(e2, r)
        - damping_term(e2, adaptation.chi_hat_1, phi_sq, p.chi1)
        - damping_term(e2, adaptation.chi_hat_2, 1.0, p.chi2)
        + speed_command_rate
    )
    return nu / gain


@jit
def step_velocity_adaptation(
    adaptation: VelocityAdaptation, e2: float, phi_sq: float, dt: float, p: VelocityLoopRecord
) -> VelocityAdaptation:
    """Explicit-Euler step of chi_hat_1, chi_hat_2 (25)."""
    return VelocityAdaptation(
        adaptive_step(e2, adaptation.chi_hat_1, phi_sq, dt, p.chi1),
        adaptive_step(e2, adaptation.chi_hat_2, 1.0, dt, p.chi2),
    )
