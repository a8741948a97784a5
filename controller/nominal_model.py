"""The controller's nominal model of the airframe: drift terms and input gains of model (8).

The paper writes the longitudinal cascade with unit input gains,

    x_i4_dot = f_i2 + x_i5,   x_i5_dot = f_i3 + x_i6,   x_i6_dot = f_i4 + delta_ie,

and leaves f_i1..f_i4 to RBF networks whose minimum-parameter form yields only a damping
term, not an estimate.  On this airframe the gains are not one: alpha -> gamma_dot is
Z_alpha = (qbar S CL_alpha + T)/(m V), about 2.5 1/s at 30 m/s, and elevator -> q_dot is
b = qbar S c Cm_de / Iyy, about -26 1/s^2 (negative: the standard elevator pitches nose-down).
So each backstepping step here is written ``x_j_dot = f_j + g_j x_{j+1}`` with the nominal
``g_j`` and a nominal drift ``f_j`` from this model; the paper's robust and adaptive terms then
only have to cover the model error (realism, stall, the other plant).  See docs/controller.md,
"Nominal model".

Everything here is numbers the testbed hands over; the controller never reads an aircraft
file.  Per follower, scalars; angles in rad, SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from controller.errors import ConfigError
from controller.jit import jit

__all__ = [
    "NominalAirframe",
    "NominalRecord",
    "dynamic_pressure_area",
    "speed_drift",
    "thrust_gain",
    "flight_path_rate",
    "alpha_gain",
    "pitch_drift",
    "elevator_gain",
]


class NominalRecord(NamedTuple):
    """The nominal airframe as the kernels read it (SI)."""

    mass_kg: float
    iyy_kg_m2: float
    wing_area_m2: float
    chord_m: float
    CL0: float
    CL_alpha: float
    CL_q: float
    CL_de: float
    CD_p: float
    k_induced: float
    Cm0: float
    Cm_alpha: float
    Cm_q: float
    Cm_de: float
    half_density: float  #: rho / 2 [kg/m^3]
    gravity_mps2: float


@dataclass(frozen=True)
class NominalAirframe:
    """Mass, geometry, aerodynamic coefficients and environment the controller assumes.

    Drag is the polar CD = CD_p + k_induced CL_lin^2 with CL_lin = CL0 + CL_alpha alpha.
    """

    mass_kg: float
    iyy_kg_m2: float
    wing_area_m2: float
    chord_m: float
    CL0: float
    CL_alpha: float
    CL_q: float
    CL_de: float
    CD_p: float
    k_induced: float
    Cm0: float
    Cm_alpha: float
    Cm_q: float
    Cm_de: float
    density_kg_m3: float
    gravity_mps2: float

    def __post_init__(self) -> None:
        for name in ("mass_kg", "iyy_kg_m2", "wing_area_m2", "chord_m", "density_kg_m3", "gravity_mps2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"nominal airframe {name} = {value!r}: must be finite and > 0")
        if not self.Cm_de < 0.0:
            raise ConfigError(f"nominal airframe Cm_de = {self.Cm_de!r}: must be < 0 (standard elevator convention)")

    def record(self) -> NominalRecord:
        return NominalRecord(
            mass_kg=float(self.mass_kg),
            iyy_kg_m2=float(self.iyy_kg_m2),
            wing_area_m2=float(self.wing_area_m2),
            chord_m=float(self.chord_m),
            CL0=float(self.CL0),
            CL_alpha=float(self.CL_alpha),
            CL_q=float(self.CL_q),
            CL_de=float(self.CL_de),
            CD_p=float(self.CD_p),
            k_induced=float(self.k_induced),
            Cm0=float(self.Cm0),
            Cm_alpha=float(self.Cm_alpha),
            Cm_q=float(self.Cm_q),
            Cm_de=float(self.Cm_de),
            half_density=0.5 * self.density_kg_m3,
            gravity_mps2=float(self.gravity_mps2),
        )


@jit
def dynamic_pressure_area(V: float, m: NominalRecord) -> float:
    """qbar S = rho V^2 S / 2 [N]."""
    return m.half_density * V * V * m.wing_area_m2


@jit
def speed_drift(V: float, gamma: float, alpha: float, m: NominalRecord) -> float:
    """f_i1 = -D/m - g sin(gamma) [m/s^2] (velocity subsystem V_dot = f_i1 + g_iV T)."""
    cl = m.CL0 + m.CL_alpha * alpha
    drag = dynamic_pressure_area(V, m) * (m.CD_p + m.k_induced * cl * cl)
    return -drag / m.mass_kg - m.gravity_mps2 * math.sin(gamma)


@jit
def thrust_gain(alpha: float, m: NominalRecord) -> float:
    """g_iV = cos(alpha)/m [1/kg]."""
    return math.cos(alpha) / m.mass_kg


@jit
def flight_path_rate(
    V: float,
    gamma: float,
    alpha: float,
    q: float,
    thrust: float,
    elevator: float,
    m: NominalRecord,
    cos_bank: float,
) -> float:
    """gamma_dot of eq. (5) [rad/s]: (L cos(phi) - m g cos(gamma) + T sin(alpha) cos(phi)) / (m V), the 3-D
    point-mass model's (docs/three-d.md); ``cos_bank`` = cos(phi), 1.0 in a 2-D flight (eq. (5) exactly, bit for
    bit: x * 1.0 = x)."""
    lift = dynamic_pressure_area(V, m) * (
        m.CL0 + m.CL_alpha * alpha + m.CL_q * m.chord_m * q / (2.0 * V) + m.CL_de * elevator
    )
    return (lift * cos_bank - m.mass_kg * m.gravity_mps2 * math.cos(gamma) + thrust * math.sin(alpha) * cos_bank) / (
        m.mass_kg * V
    )


@jit
def alpha_gain(V: float, thrust: float, m: NominalRecord, cos_bank: float) -> float:
    """Z_alpha = d(gamma_dot)/d(alpha) = (qbar S CL_alpha + T) cos(phi) / (m V) [1/s] (small alpha; ``cos_bank``
    as :func:`flight_path_rate`'s)."""
    return (dynamic_pressure_area(V, m) * m.CL_alpha + thrust) * cos_bank / (m.mass_kg * V)


@jit
def pitch_drift(V: float, alpha: float, q: float, m: NominalRecord) -> float:
    """f_i4: q_dot without the elevator, qbar S c (Cm0 + Cm_alpha alpha + Cm_q c q/2V)/Iyy [rad/s^2]."""
    return (
        dynamic_pressure_area(V, m)
        * m.chord_m
        * (m.Cm0 + m.Cm_alpha * alpha + m.Cm_q * m.chord_m * q / (2.0 * V))
        / m.iyy_kg_m2
    )


@jit
def elevator_gain(V: float, m: NominalRecord) -> float:
    """b = d(q_dot)/d(elevator) = qbar S c Cm_de / Iyy [1/s^2], negative."""
    return dynamic_pressure_area(V, m) * m.chord_m * m.Cm_de / m.iyy_kg_m2
