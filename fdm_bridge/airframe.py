"""Airframe data in SI, read back through JSBSim from the aircraft XML.

The XML is the single source of every number: the simplified plant and the
controller's nominal models use the :class:`Airframe` built here, and JSBSim
flies the same XML.  ``tests/unit/fdm_bridge/test_airframe.py`` parses the XML
independently and checks that both agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache

from aircraft import DEFAULT_AIRCRAFT
from fdm_bridge import properties as P
from fdm_bridge.jsbsim_session import JSBSimSession
from fdm_bridge.units import FT_TO_M, SLUG_FT2_TO_KG_M2, SLUG_FT3_TO_KG_M3, SLUG_TO_KG

#: Earth rotation rate used by JSBSim's default planet (WGS84) [rad/s].
EARTH_ROTATION_RAD_S = 7.292115e-5


@dataclass(frozen=True)
class AeroCoefficients:
    """Dimensionless stability and control derivatives (Beard & McLain notation).

    Rates enter non-dimensionally: CL_q and Cm_q multiply c q / (2 V); the
    lateral rate derivatives multiply b p / (2 V) and b r / (2 V).  Drag is the
    polar CD = CD_p + CL_lin^2 / (pi e AR) with CL_lin = CL0 + CL_alpha alpha.
    """

    CL0: float
    CL_alpha: float
    CL_q: float
    CL_de: float
    CD_p: float
    oswald_e: float
    Cm0: float
    Cm_alpha: float
    Cm_q: float
    Cm_de: float
    CY_beta: float
    CY_dr: float
    Cl_beta: float
    Cl_p: float
    Cl_r: float
    Cl_da: float
    Cl_dr: float
    Cn_beta: float
    Cn_p: float
    Cn_r: float
    Cn_da: float
    Cn_dr: float


@dataclass(frozen=True)
class Airframe:
    """Mass, geometry, aerodynamics and actuator limits of one aircraft (SI)."""

    name: str
    mass_kg: float
    iyy_kg_m2: float
    wing_area_m2: float
    span_m: float
    chord_m: float
    coefficients: AeroCoefficients
    elevator_limit_rad: float
    thrust_min_n: float
    thrust_max_n: float

    @property
    def aspect_ratio(self) -> float:
        return self.span_m**2 / self.wing_area_m2

    @property
    def induced_drag_factor(self) -> float:
        """1 / (pi e AR)."""
        return 1.0 / (math.pi * self.coefficients.oswald_e * self.aspect_ratio)


@dataclass(frozen=True)
class Environment:
    """Air and gravity the simplified plant uses, matched to JSBSim at one altitude.

    ``gravity_mps2`` is the apparent gravity in JSBSim's rotating-Earth frame on
    the equator (gravitation minus the centripetal term Omega^2 r), which is
    what a trimmed aircraft's lift balances there.
    """

    altitude_m: float
    density_kg_m3: float
    gravity_mps2: float


@lru_cache(maxsize=8)
def load_airframe(aircraft: str = DEFAULT_AIRCRAFT) -> Airframe:
    """Read mass, geometry, coefficients and limits of ``aircraft`` through JSBSim."""
    s = JSBSimSession(aircraft)
    s.run_ic()
    coef = AeroCoefficients(**{f.name: s.get(P.COEFFICIENT_PREFIX + f.name) for f in fields(AeroCoefficients)})
    return Airframe(
        name=aircraft,
        mass_kg=s.get(P.MASS_SLUG) * SLUG_TO_KG,
        iyy_kg_m2=s.get(P.IYY_SLUG_FT2) * SLUG_FT2_TO_KG_M2,
        wing_area_m2=s.get(P.WING_AREA_FT2) * FT_TO_M**2,
        span_m=s.get(P.WING_SPAN_FT) * FT_TO_M,
        chord_m=s.get(P.CHORD_FT) * FT_TO_M,
        coefficients=coef,
        elevator_limit_rad=s.get(P.ELEVATOR_LIMIT_RAD),
        thrust_min_n=s.get(P.THRUST_MIN_N),
        thrust_max_n=s.get(P.THRUST_MAX_N),
    )


@lru_cache(maxsize=64)
def environment_at(altitude_m: float, aircraft: str = DEFAULT_AIRCRAFT) -> Environment:
    """Density and apparent gravity JSBSim uses at ``altitude_m`` on the equator."""
    s = JSBSimSession(aircraft)
    s.set(P.IC_ALTITUDE_FT, altitude_m / FT_TO_M)
    s.set(P.IC_LATITUDE_DEG, 0.0)
    s.set(P.IC_LONGITUDE_DEG, 0.0)
    s.set(P.IC_AIRSPEED_FPS, 30.0 / FT_TO_M)
    s.run_ic()
    radius_m = s.get(P.RADIUS_FT) * FT_TO_M
    g = s.get(P.GRAVITY_FPS2) * FT_TO_M - EARTH_ROTATION_RAD_S**2 * radius_m
    return Environment(
        altitude_m=float(altitude_m), density_kg_m3=s.get(P.DENSITY_SLUG_FT3) * SLUG_FT3_TO_KG_M3, gravity_mps2=g
    )


__all__ = ["AeroCoefficients", "Airframe", "Environment", "load_airframe", "environment_at"]
