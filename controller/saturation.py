"""Improved dynamic systems for input saturation (Section 3.2.2 eqs. 24-28, 3.2.3 eqs. 30, 34-36).

Thrust (generalised to limits (T_min, T_max); the paper's T_min = 0):

    T = T_mid + T_half tanh(T_f / T_half),  T_mid = (T_max + T_min)/2,  T_half = (T_max - T_min)/2
      (= T_max/2 + T_max/2 tanh(2 T_f / T_max) for T_min = 0, eq. 26)
    dT/dT_f = sech^2(T_f / T_half)
    T_f_dot = k25 T_bar_f,   zeta_1_dot = -k23 zeta_1 + Delta_T,   Delta_T = T_dot - T_bar_f
    T_bar_f = -k24 e_T - g_iV e_2 + T_bar_dot_o - k23 zeta_1 - e_T chi_3 / (2 xi_4^2)     (27)
    chi_3_dot = g23 (e_T^2 / (2 xi_4^2) - h23 chi_3)                                       (28)
    e_T = T - T_bar - zeta_1                                                                (24)

Elevator:

    delta = delta_max tanh(delta_f / delta_max),  d delta / d delta_f = sech^2(delta_f / delta_max)  (34)
    delta_f_dot = k39 delta_bar_f,  zeta_2_dot = -k37 zeta_2 + Delta_delta,  Delta_delta = delta_dot - delta_bar_f
    delta_bar_f = -k38 e_delta - e_6 + delta_bar_dot_o - k37 zeta_2 - e_delta chi_10 / (2 xi_11^2)  (35)
    chi_10_dot = g37 (e_delta^2 / (2 xi_11^2) - h37 chi_10)                                 (36)
    e_delta = delta - delta_bar - zeta_2                                                    (30)

One set of functions for both inputs: the elevator system (34)-(36) is (26)-(28) with the limits
(-delta_max, delta_max) and the gains renamed (k37, k38, k39, g37, h37, xi11 for k23, k24, k25,
g23, h23, xi4): with symmetric limits T_mid = 0 and T_half = delta_max, so the generalised thrust
map (26) is exactly (34).  Both :meth:`ThrustDynamicsParams.record` and
:meth:`ElevatorDynamicsParams.record` therefore give an :class:`IdsbcRecord` in the thrust form,
and the ``thrust_*`` functions below, called with the elevator's record, are (30), (34)-(36)
(the tests check them against the printed elevator forms).  The elevator's cross term ``e_6``
of (35) enters as ``g_speed * e_speed`` with whatever gain the caller passes (b e_i6 in the
controller).

Corrections to the printed text (recorded in docs/controller.md): (27) the cross term is
``-g_iV e_i2`` (as used in eq. 48), not ``-g_iV^{-1} e_i2``; (28) the denominator is ``2 xi_4^2``
(printed as an epsilon); in (27) and (35) ``T_bar_dot_o`` / ``delta_bar_dot_o`` are the
differentiator estimates of the derivatives of the *commands* T_bar and delta_bar.

Open interval: tanh(x) rounds to exactly +-1.0 in float64 for |x| > ~19.06, which would put T on
T_min/T_max.  The map therefore clips its result to the closed interval
[nextafter(lo, +inf), nextafter(hi, -inf)] (precomputed in the record), so T is strictly inside
(T_min, T_max) and delta strictly inside (-delta_max, delta_max) for every finite input (NaN
stays NaN).

Note: T_f(0) = 0 (the paper's zero initial inputs) means T(0) = T_mid = 60 N for (0, 120) N;
use :func:`thrust_intermediate` to start from a trim thrust instead.

Discretisation: explicit Euler at the control step, every right-hand side evaluated at the
state at the start of the step (:func:`step_thrust_dynamics`).

Everything here is per follower, on scalars, ``@jit`` (:mod:`controller.jit`); the channel
interface built on it is :mod:`controller.saturation_idsbc`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from controller.errors import ConfigError
from controller.jit import jit
from controller.prescribed_performance import sech_squared
from controller.saturation_none import clip_to_interval

__all__ = [
    "ThrustDynamicsParams",
    "ElevatorDynamicsParams",
    "IdsbcRecord",
    "IdsbcState",
    "thrust_from_intermediate",
    "thrust_sensitivity",
    "thrust_intermediate",
    "thrust_error",
    "thrust_rate_command",
    "thrust_deviation",
    "step_thrust_dynamics",
]


def _check_positive(values: dict[str, float]) -> None:
    bad = {k: v for k, v in values.items() if not (np.isfinite(v) and v > 0.0)}
    if bad:
        raise ConfigError(f"parameters must be finite and > 0: {bad}")


class IdsbcRecord(NamedTuple):
    """One improved dynamic system (26)-(28) or (34)-(36) as the kernels read it, thrust form.

    Units: u is the input (N for thrust, rad for the elevator).  Elevator names in brackets.
    """

    lower: float  #: T_min [-delta_max]  [u]
    upper: float  #: T_max [delta_max]  [u]
    mid: float  #: T_mid = (T_max + T_min)/2  [0]  [u]
    half: float  #: T_half = (T_max - T_min)/2  [delta_max]  [u]
    open_lower: float  #: nextafter(lower, +inf): the smallest value the map (26) returns [u]
    open_upper: float  #: nextafter(upper, -inf): the largest value the map (26) returns [u]
    k23: float  #: decay of zeta_1 [k37]  [1/s]
    k24: float  #: error gain of (27) [k38]  [1/s]
    k25: float  #: gain of T_f_dot = k25 T_bar_f [k39]  [-]
    g23: float  #: learning rate of chi_3 (28) [g37]
    h23: float  #: leakage of chi_3 (28) [h37]  [-]
    two_xi_squared: float  #: 2 xi_4^2 [2 xi_11^2]


def _idsbc_record(
    lower: float, upper: float, k23: float, k24: float, k25: float, g23: float, h23: float, xi: float
) -> IdsbcRecord:
    return IdsbcRecord(
        lower=float(lower),
        upper=float(upper),
        mid=0.5 * (upper + lower),
        half=0.5 * (upper - lower),
        open_lower=float(np.nextafter(lower, np.inf)),
        open_upper=float(np.nextafter(upper, -np.inf)),
        k23=float(k23),
        k24=float(k24),
        k25=float(k25),
        g23=float(g23),
        h23=float(h23),
        two_xi_squared=2.0 * xi**2,
    )


@dataclass(frozen=True)
class ThrustDynamicsParams:
    """Thrust dynamic system (26)-(28).  Defaults: Section 4 where printed, else our choice.

    Attributes:
        t_min, t_max: thrust limits [N]; paper (0, 120).
        k23, k24, k25: k_i2[3..5] = 1, 5, 2 (Section 4).  [1/s, 1/s, -]
        g23, h23: adaptive gains g_i23 = 0.01, h_i23 = 0.01 (Section 4).
        xi4: xi_4i, the Young's-inequality constant of (27)-(28); not given; 1.0 (neutral scaling).
    """

    t_min: float = 0.0
    t_max: float = 120.0
    k23: float = 1.0
    k24: float = 5.0
    k25: float = 2.0
    g23: float = 0.01
    h23: float = 0.01
    xi4: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.t_min) and np.isfinite(self.t_max) and self.t_max > self.t_min):
            raise ConfigError(f"need finite t_min < t_max, got ({self.t_min}, {self.t_max})")
        _check_positive(
            {"k23": self.k23, "k24": self.k24, "k25": self.k25, "g23": self.g23, "h23": self.h23, "xi4": self.xi4}
        )

    @property
    def t_mid(self) -> float:
        """(T_max + T_min)/2 [N]."""
        return 0.5 * (self.t_max + self.t_min)

    @property
    def t_half(self) -> float:
        """(T_max - T_min)/2 [N]."""
        return 0.5 * (self.t_max - self.t_min)

    def record(self) -> IdsbcRecord:
        """The record of (26)-(28) for the kernels."""
        return _idsbc_record(self.t_min, self.t_max, self.k23, self.k24, self.k25, self.g23, self.h23, self.xi4)


@dataclass(frozen=True)
class ElevatorDynamicsParams:
    """Elevator dynamic system (34)-(36).  Defaults: Section 4 where printed, else our choice.

    Attributes:
        delta_max: |delta_ie| limit [rad]; paper 0.8.
        k37, k38, k39: not given; 1, 5, 2, mirroring the thrust channel's k23, k24, k25 since
            (34)-(36) repeat the structure of (26)-(28).
        g37, h37: g_i37 = 2, h_i37 = 0.051 (Section 4).
        xi11: xi_11i, the Young's-inequality constant of (35)-(36); not given; 1.0 (as xi4).
    """

    delta_max: float = 0.8
    k37: float = 1.0
    k38: float = 5.0
    k39: float = 2.0
    g37: float = 2.0
    h37: float = 0.051
    xi11: float = 1.0

    def __post_init__(self) -> None:
        _check_positive(
            {
                "delta_max": self.delta_max,
                "k37": self.k37,
                "k38": self.k38,
                "k39": self.k39,
                "g37": self.g37,
                "h37": self.h37,
                "xi11": self.xi11,
            }
        )

    def record(self) -> IdsbcRecord:
        """The record of (34)-(36) in the thrust form (module docstring): limits +-delta_max,
        k37, k38, k39, g37, h37, xi11 in the places of k23, k24, k25, g23, h23, xi4."""
        return _idsbc_record(
            -self.delta_max, self.delta_max, self.k37, self.k38, self.k39, self.g37, self.h37, self.xi11
        )


class IdsbcState(NamedTuple):
    """State of one follower's improved dynamic system (thrust: elevator names in brackets)."""

    intermediate: float  #: T_if [delta_ief], the intermediate signal of (26) [(34)]  [N or rad]
    zeta: float  #: zeta_i1 [zeta_i2], the auxiliary compensation state  [N or rad]
    chi_hat: float  #: chi_hat_i3 [chi_hat_i10], the adaptive estimate of (28) [(36)]


@jit
def thrust_from_intermediate(thrust_f: float, rec: IdsbcRecord) -> float:
    """T = T_mid + T_half tanh(T_f / T_half) (eq. 26; eq. 34 with the elevator record) [N or rad],
    strictly inside (T_min, T_max): clipped to [open_lower, open_upper]."""
    return clip_to_interval(rec.mid + rec.half * math.tanh(thrust_f / rec.half), rec.open_lower, rec.open_upper)


@jit
def thrust_sensitivity(thrust_f: float, rec: IdsbcRecord) -> float:
    """dT/dT_f = sech^2(T_f / T_half) (= cosh^-2(2 T_f / T_max) for T_min = 0), in [0, 1] [-]."""
    return sech_squared(thrust_f / rec.half)


@jit
def thrust_intermediate(thrust: float, rec: IdsbcRecord) -> float:
    """Inverse of (26) / (34): T_f = T_half artanh((T - T_mid)/T_half) [N or rad], T in (T_min, T_max).

    On a limit the result is +-inf, beyond the limits NaN (as numpy's arctanh), compiled or not.
    """
    x = (thrust - rec.mid) / rec.half
    if x == 1.0 or x == -1.0:
        return x * math.inf
    if not abs(x) < 1.0:
        return math.nan
    return rec.half * math.atanh(x)


@jit
def thrust_error(thrust: float, thrust_command: float, zeta_1: float) -> float:
    """e_iT = T_i - T_bar_i - zeta_i1 (eq. 24) [N]; e_idelta of (30) with the elevator's values [rad]."""
    return thrust - thrust_command - zeta_1


@jit
def thrust_rate_command(
    e_thrust: float,
    e_speed: float,
    g_speed: float,
    thrust_command_rate: float,
    zeta_1: float,
    chi_hat_3: float,
    rec: IdsbcRecord,
) -> float:
    """T_bar_if of eq. (27) with the corrected cross term -g_iV e_i2 [N/s]; delta_bar_ief of (35)
    with the elevator record [rad/s].

    Args:
        e_thrust: e_iT (24) [N] (elevator: e_idelta (30) [rad]).
        e_speed: e_i2 = V_i - V_bar_i [m/s] (elevator: the error of the cross term, e_i6 [rad/s]).
        g_speed: g_iV = cos(alpha_i) / m_i [1/kg] (elevator: the cross term's gain, 1 as (35) is
            printed, the elevator gain b [1/s^2] as the controller passes it).
        thrust_command_rate: differentiator estimate of dT_bar_i/dt [N/s] (d delta_bar_ie/dt [rad/s]).
        zeta_1, chi_hat_3: current states (elevator: zeta_2, chi_hat_10).
    """
    return (
        -rec.k24 * e_thrust
        - g_speed * e_speed
        + thrust_command_rate
        - rec.k23 * zeta_1
        - e_thrust * chi_hat_3 / rec.two_xi_squared
    )


@jit
def thrust_deviation(thrust_f: float, thrust_rate: float, rec: IdsbcRecord) -> float:
    """Delta_T = T_dot - T_bar_f with T_dot = sech^2(T_f/T_half) k25 T_bar_f [N/s] (Delta_delta [rad/s])."""
    return (rec.k25 * thrust_sensitivity(thrust_f, rec) - 1.0) * thrust_rate


@jit
def step_thrust_dynamics(
    state: IdsbcState, thrust_rate: float, e_thrust: float, dt: float, rec: IdsbcRecord
) -> IdsbcState:
    """One explicit-Euler step of (T_f, zeta_1, chi_hat_3) of (26)-(28) over dt [s] ((34)-(36) likewise).

    Args:
        state: state at the start of the step.
        thrust_rate: T_bar_if from :func:`thrust_rate_command` [N/s].
        e_thrust: e_iT at the start of the step [N].
    """
    deviation = thrust_deviation(state.intermediate, thrust_rate, rec)
    return IdsbcState(
        intermediate=state.intermediate + dt * rec.k25 * thrust_rate,
        zeta=state.zeta + dt * (-rec.k23 * state.zeta + deviation),
        chi_hat=state.chi_hat + dt * rec.g23 * (e_thrust * e_thrust / rec.two_xi_squared - rec.h23 * state.chi_hat),
    )
