"""The aircraft's longitudinal aerodynamic model, for one follower, compiled.

The same model as the ``<aerodynamics>`` section of the aircraft XML (a test compares the two
force by force), with qbar = rho V^2 / 2 and the rate terms non-dimensional (c q / (2 V)):

    CL_lin = CL0 + CL_alpha alpha
    CL     = (1 - sigma) CL_lin + sigma 2 sign(alpha) sin^2(alpha) cos(alpha)   (stall blend)
    L      = qbar S (CL + CL_q c q / (2 V) + CL_de delta_e)
    D      = qbar S (CD_p + CL_lin^2 / (pi e AR))                               (drag polar)
    M      = qbar S c (Cm0 + Cm_alpha alpha + Cm_q c q / (2 V) + Cm_de delta_e)

with Beard & McLain's sigma(alpha) (eq. 4.10) when the stall is on, else sigma = 0.

Every function is a ``@jit`` function of scalars and records (:func:`controller.jit.jit`;
with ``NUMBA_DISABLE_JIT=1`` the same source runs as Python): the simplified plant's kernel
(:mod:`fdm_bridge.simplified_kernel`) and the trim call them, so this is the one copy of the
model.  The records are built once from the :class:`~fdm_bridge.airframe.Airframe` and the
:class:`~fdm_bridge.options.RealismOptions` by :func:`airframe_record` and :func:`stall_record`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from controller.jit import jit
from fdm_bridge.airframe import Airframe
from fdm_bridge.options import RealismOptions

__all__ = [
    "AirframeRecord",
    "StallRecord",
    "LINEAR_LIFT",
    "airframe_record",
    "stall_record",
    "logistic",
    "stall_blend",
    "lift_coefficient_alpha",
    "longitudinal_forces",
    "pitch_effectiveness",
]


class AirframeRecord(NamedTuple):
    """The longitudinal airframe as the kernels read it (SI; coefficients dimensionless)."""

    mass_kg: float
    iyy_kg_m2: float
    wing_area_m2: float  #: S
    chord_m: float  #: c
    CL0: float
    CL_alpha: float  #: [1/rad]
    CL_q: float  #: multiplies c q / (2 V)
    CL_de: float  #: [1/rad]
    CD_p: float
    induced_drag_factor: float  #: 1 / (pi e AR)
    Cm0: float
    Cm_alpha: float  #: [1/rad]
    Cm_q: float  #: multiplies c q / (2 V)
    Cm_de: float  #: [1/rad], negative: + elevator pitches nose down
    elevator_limit_rad: float  #: the elevator moves in +-elevator_limit_rad
    thrust_min_n: float
    thrust_max_n: float


class StallRecord(NamedTuple):
    """The stall blend: lift blended to a flat plate past ``alpha0_rad`` when ``enabled``."""

    enabled: bool
    rate: float  #: the sigmoid's transition rate M [1/rad]
    alpha0_rad: float  #: the cutoff angle of attack alpha_0 [rad]


LINEAR_LIFT = StallRecord(enabled=False, rate=0.0, alpha0_rad=0.0)
"""No stall: CL = CL0 + CL_alpha alpha at every angle of attack."""


def airframe_record(airframe: Airframe) -> AirframeRecord:
    """The record of ``airframe``'s longitudinal numbers."""
    c = airframe.coefficients
    return AirframeRecord(
        mass_kg=float(airframe.mass_kg),
        iyy_kg_m2=float(airframe.iyy_kg_m2),
        wing_area_m2=float(airframe.wing_area_m2),
        chord_m=float(airframe.chord_m),
        CL0=float(c.CL0),
        CL_alpha=float(c.CL_alpha),
        CL_q=float(c.CL_q),
        CL_de=float(c.CL_de),
        CD_p=float(c.CD_p),
        induced_drag_factor=float(airframe.induced_drag_factor),
        Cm0=float(c.Cm0),
        Cm_alpha=float(c.Cm_alpha),
        Cm_q=float(c.Cm_q),
        Cm_de=float(c.Cm_de),
        elevator_limit_rad=float(airframe.elevator_limit_rad),
        thrust_min_n=float(airframe.thrust_min_n),
        thrust_max_n=float(airframe.thrust_max_n),
    )


def stall_record(realism: RealismOptions) -> StallRecord:
    """The stall blend of ``realism`` (``enabled`` = ``realism.stall``)."""
    return StallRecord(
        enabled=bool(realism.stall), rate=float(realism.stall_rate), alpha0_rad=float(realism.stall_alpha0_rad)
    )


@jit
def logistic(x: float) -> float:
    """1 / (1 + e^{-x}) (scipy's ``expit``), in a form whose exp never overflows: 0 or 1 in the tails."""
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


@jit
def stall_blend(alpha: float, transition_rate: float, cutoff_rad: float) -> float:
    """Beard & McLain's sigma(alpha) in [0, 1]: 0 in the linear range, 1 past stall.

    sigma = (1 + e^{-M(a-a0)} + e^{M(a+a0)}) / ((1 + e^{-M(a-a0)})(1 + e^{M(a+a0)})),
    written as 1 - logistic(-M(a-a0)) logistic(M(a+a0)), which never overflows.
    alpha [rad], transition_rate M [1/rad], cutoff_rad a0 [rad].
    """
    return 1.0 - logistic(-transition_rate * (alpha - cutoff_rad)) * logistic(transition_rate * (alpha + cutoff_rad))


@jit
def lift_coefficient_alpha(alpha: float, airframe: AirframeRecord, stall: StallRecord) -> float:
    """CL(alpha) at angle of attack alpha [rad]: CL0 + CL_alpha alpha, blended to the flat plate
    2 sign(alpha) sin^2(alpha) cos(alpha) past stall when ``stall.enabled``."""
    linear = airframe.CL0 + airframe.CL_alpha * alpha
    if not stall.enabled:
        return linear
    sigma = stall_blend(alpha, stall.rate, stall.alpha0_rad)
    s = math.sin(alpha)
    flat_plate = 2.0 * math.copysign(1.0, alpha) * (s * s) * math.cos(alpha)
    return (1.0 - sigma) * linear + sigma * flat_plate


@jit
def longitudinal_forces(
    V: float,
    alpha: float,
    q: float,
    elevator_rad: float,
    density_kg_m3: float,
    airframe: AirframeRecord,
    stall: StallRecord,
) -> tuple[float, float, float]:
    """(lift [N], drag [N], pitching moment about the CG [N m]) of one follower (module docstring).

    Airspeed V [m/s], angle of attack alpha [rad], pitch rate q [rad/s], elevator [rad, + trailing
    edge down], air density [kg/m^3]; scalars.
    """
    qbar_s = 0.5 * density_kg_m3 * V * V * airframe.wing_area_m2
    chord_factor = airframe.chord_m / (2.0 * V)
    cl_lin = airframe.CL0 + airframe.CL_alpha * alpha
    lift = qbar_s * (
        lift_coefficient_alpha(alpha, airframe, stall)
        + airframe.CL_q * chord_factor * q
        + airframe.CL_de * elevator_rad
    )
    drag = qbar_s * (airframe.CD_p + airframe.induced_drag_factor * cl_lin * cl_lin)
    moment = (
        qbar_s
        * airframe.chord_m
        * (airframe.Cm0 + airframe.Cm_alpha * alpha + airframe.Cm_q * chord_factor * q + airframe.Cm_de * elevator_rad)
    )
    return lift, drag, moment


@jit
def pitch_effectiveness(V: float, density_kg_m3: float, airframe: AirframeRecord) -> float:
    """d(q_dot)/d(elevator) = qbar S c Cm_de / Iyy [1/s^2] at airspeed V [m/s]; negative
    (positive elevator pitches nose down)."""
    qbar = 0.5 * density_kg_m3 * V * V
    return qbar * airframe.wing_area_m2 * airframe.chord_m * airframe.Cm_de / airframe.iyy_kg_m2
