"""Flight-path-angle subsystem: the backstepping chain (31)-(33).

Each step is written ``x_j_dot = f_j + g_j x_{j+1}`` with the nominal drift f_j and gain g_j
of :mod:`controller.nominal_model` (the paper's model (8) has g_j = 1 and leaves f_j to the
RBF; docs/controller.md explains why this airframe needs both):

    gamma: nu_4 = -f_g - k31 e4 - k32 sig^r(e4) + gamma_bar_dot - e4 (chi4 phi^T phi/2xi5^2 + chi5/2xi6^2)
           alpha_bar = nu_4 / Z_alpha
    alpha: nu_5 = -f_a - k33 e5 - k34 sig^r(e5) + alpha_bar_dot - Z_alpha e4
                  - e5 (chi6 phi^T phi/2xi7^2 + chi7/2xi8^2),          q_bar = nu_5      (f_a = -gamma_dot)
    q:     nu_6 = -f_q - k35 e6 - k36 sig^r(e6) + q_bar_dot - e5
                  - e6 (chi8 phi^T phi/2xi9^2 + chi9/2xi10^2),
           delta_bar + zeta_2 = nu_6 / b                                   (b = qbar S c Cm_de/Iyy < 0)

The adaptive laws pair as the control law does (notes: chi4, chi5 with e4; chi6, chi7 with
e5; chi8, chi9 with e6; the printed e_i8 is a typo).  delta_bar is a physical deflection in the
standard convention (+ trailing edge down); the elevator dynamic system (34)-(36) of
:mod:`controller.saturation` keeps it inside +-delta_max, its cross term becoming -b e6 (the
coupling b e6 e_delta that V_i6 receives when q_dot = f_q + b delta).  Per follower, scalars.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from controller.adaptive import AdaptiveGains, AdaptiveRecord, adaptive_step, damping_term, sig
from controller.errors import ConfigError
from controller.jit import jit
from controller.saturation import ElevatorDynamicsParams

__all__ = [
    "FlightPathLoopParams",
    "FlightPathLoopRecord",
    "FlightPathAdaptation",
    "alpha_command",
    "pitch_rate_command",
    "desired_elevator",
    "step_flight_path_adaptation",
]


class FlightPathLoopRecord(NamedTuple):
    k31: float
    k32: float
    k33: float
    k34: float
    k35: float
    k36: float
    chi4: AdaptiveRecord
    chi5: AdaptiveRecord
    chi6: AdaptiveRecord
    chi7: AdaptiveRecord
    chi8: AdaptiveRecord
    chi9: AdaptiveRecord
    cross_coupling: float


class FlightPathAdaptation(NamedTuple):
    """The flight-path loop's adaptive estimates of one follower (32)-(33)."""

    chi_hat_4: float
    chi_hat_5: float
    chi_hat_6: float
    chi_hat_7: float
    chi_hat_8: float
    chi_hat_9: float


@dataclass(frozen=True)
class FlightPathLoopParams:
    """Gains of (31)-(36).

    The printed k_i3 = [1, 1, 0.3, 0.3, 2, 3] make the alpha loop (k33 = 0.3) slower than the
    gamma loop around it; defaults here separate the time scales (docs/controller.md, "Gains").
    Adaptive gains g_i3, h_i3 are the paper's; the xi's (not given) are 1.
    """

    k31: float = 1.0
    k32: float = 0.3
    k33: float = 3.0
    k34: float = 0.3
    k35: float = 8.0
    k36: float = 1.0
    chi4: AdaptiveGains = AdaptiveGains(g=1.0, h=0.5, xi=1.0)
    chi5: AdaptiveGains = AdaptiveGains(g=0.2, h=0.1, xi=1.0)
    chi6: AdaptiveGains = AdaptiveGains(g=1.0, h=0.5, xi=1.0)
    chi7: AdaptiveGains = AdaptiveGains(g=0.5, h=0.1, xi=1.0)
    chi8: AdaptiveGains = AdaptiveGains(g=3.0, h=0.2, xi=1.0)
    chi9: AdaptiveGains = AdaptiveGains(g=0.5, h=0.1, xi=1.0)
    elevator: ElevatorDynamicsParams = field(default_factory=lambda: ElevatorDynamicsParams(k37=1.0, k38=20.0, k39=1.0))
    cross_coupling: float = 1.0
    """Weight of the -b e6 cross term of (35) (1 = as derived)."""

    def __post_init__(self) -> None:
        for name in ("k31", "k32", "k33", "k34", "k35", "k36", "cross_coupling"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"flight-path loop {name} = {value!r}: must be finite and >= 0")

    def record(self) -> FlightPathLoopRecord:
        return FlightPathLoopRecord(
            k31=float(self.k31),
            k32=float(self.k32),
            k33=float(self.k33),
            k34=float(self.k34),
            k35=float(self.k35),
            k36=float(self.k36),
            chi4=self.chi4.record(),
            chi5=self.chi5.record(),
            chi6=self.chi6.record(),
            chi7=self.chi7.record(),
            chi8=self.chi8.record(),
            chi9=self.chi9.record(),
            cross_coupling=float(self.cross_coupling),
        )


@jit
def alpha_command(
    e4: float,
    drift: float,
    alpha_gain: float,
    gamma_command_rate: float,
    phi_sq: float,
    a: FlightPathAdaptation,
    p: FlightPathLoopRecord,
    r: float,
) -> float:
    """alpha_bar [rad] (31, first line): drift = f_g of gamma_dot = f_g + Z_alpha alpha [rad/s]."""
    nu = (
        -drift
        - p.k31 * e4
        - p.k32 * sig(e4, r)
        + gamma_command_rate
        - damping_term(e4, a.chi_hat_4, phi_sq, p.chi4)
        - damping_term(e4, a.chi_hat_5, 1.0, p.chi5)
    )
    return nu / alpha_gain


@jit
def pitch_rate_command(
    e4: float,
    e5: float,
    drift: float,
    alpha_gain: float,
    alpha_command_rate: float,
    phi_sq: float,
    a: FlightPathAdaptation,
    p: FlightPathLoopRecord,
    r: float,
) -> float:
    """q_bar [rad/s] (31, second line): drift = f_a = -gamma_dot [rad/s]."""
    return (
        -drift
        - p.k33 * e5
        - p.k34 * sig(e5, r)
        + alpha_command_rate
        - alpha_gain * e4
        - damping_term(e5, a.chi_hat_6, phi_sq, p.chi6)
        - damping_term(e5, a.chi_hat_7, 1.0, p.chi7)
    )


@jit
def desired_elevator(
    e5: float,
    e6: float,
    drift: float,
    elevator_gain: float,
    pitch_rate_command_rate: float,
    phi_sq: float,
    a: FlightPathAdaptation,
    p: FlightPathLoopRecord,
    r: float,
) -> float:
    """nu_6 / b of (31, third line) [rad, standard convention]: the elevator the law wants
    (delta_bar + zeta_2); drift = f_q [rad/s^2], elevator_gain = b [1/s^2]."""
    nu = (
        -drift
        - p.k35 * e6
        - p.k36 * sig(e6, r)
        + pitch_rate_command_rate
        - e5
        - damping_term(e6, a.chi_hat_8, phi_sq, p.chi8)
        - damping_term(e6, a.chi_hat_9, 1.0, p.chi9)
    )
    return nu / elevator_gain


@jit
def step_flight_path_adaptation(
    a: FlightPathAdaptation, e4: float, e5: float, e6: float, phi_sq: float, dt: float, p: FlightPathLoopRecord
) -> FlightPathAdaptation:
    """Explicit-Euler step of chi_hat_4..9 (32)-(33)."""
    return FlightPathAdaptation(
        adaptive_step(e4, a.chi_hat_4, phi_sq, dt, p.chi4),
        adaptive_step(e4, a.chi_hat_5, 1.0, dt, p.chi5),
        adaptive_step(e5, a.chi_hat_6, phi_sq, dt, p.chi6),
        adaptive_step(e5, a.chi_hat_7, 1.0, dt, p.chi7),
        adaptive_step(e6, a.chi_hat_8, phi_sq, dt, p.chi8),
        adaptive_step(e6, a.chi_hat_9, 1.0, dt, p.chi9),
    )
