"""Shared fixtures: an airframe and environment built from the XML without JSBSim."""

from __future__ import annotations

import pytest

from tests.xml_reference import declared_properties, metrics


@pytest.fixture(scope="session")
def xml_airframe():
    """The Aerosonde airframe from a plain XML parse (no JSBSim)."""
    from fdm_bridge.airframe import AeroCoefficients, Airframe

    props = declared_properties()
    coef = AeroCoefficients(**{k.split("/")[-1]: v for k, v in props.items() if k.startswith("aero/coef/")})
    return Airframe(
        name="aerosonde",
        coefficients=coef,
        elevator_limit_rad=props["fcs/elevator-limit-rad"],
        thrust_min_n=props["propulsion/thrust-min-n"],
        thrust_max_n=props["propulsion/thrust-max-n"],
        **metrics(),
    )


@pytest.fixture(scope="session")
def isa_300m():
    """ISA troposphere at 300 m (independent of JSBSim) and equatorial apparent gravity.

    rho = rho0 (1 - L h / T0)^(g0 M / (R L) - 1); gravity is JSBSim's value at
    300 m on the equator (WGS84 with J2, minus Omega^2 r), only used here as a
    number to build the fixture.
    """
    from fdm_bridge.airframe import Environment

    T0, L, rho0, g0, R_over_M = 288.15, 0.0065, 1.225, 9.80665, 287.05287
    h = 300.0
    rho = rho0 * (1.0 - L * h / T0) ** (g0 / (R_over_M * L) - 1.0)
    return Environment(altitude_m=h, density_kg_m3=rho, gravity_mps2=9.7794)
