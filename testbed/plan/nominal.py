"""Hand the controller the numbers of its nominal model, taken from the bridge's airframe."""

from __future__ import annotations

from controller.nominal_model import NominalAirframe
from fdm_bridge.airframe import Airframe, Environment


def nominal_airframe(airframe: Airframe, environment: Environment) -> NominalAirframe:
    """The controller's :class:`NominalAirframe` for ``airframe`` flying in ``environment``."""
    c = airframe.coefficients
    return NominalAirframe(
        mass_kg=airframe.mass_kg,
        iyy_kg_m2=airframe.iyy_kg_m2,
        wing_area_m2=airframe.wing_area_m2,
        chord_m=airframe.chord_m,
        CL0=c.CL0,
        CL_alpha=c.CL_alpha,
        CL_q=c.CL_q,
        CL_de=c.CL_de,
        CD_p=c.CD_p,
        k_induced=airframe.induced_drag_factor,
        Cm0=c.Cm0,
        Cm_alpha=c.Cm_alpha,
        Cm_q=c.Cm_q,
        Cm_de=c.Cm_de,
        density_kg_m3=environment.density_kg_m3,
        gravity_mps2=environment.gravity_mps2,
    )
