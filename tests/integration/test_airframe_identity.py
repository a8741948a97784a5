"""The simplified plant and JSBSim use identical airframe numbers and the same aerodynamic model."""

import dataclasses

import numpy as np
import pytest

from fdm_bridge import properties as P
from fdm_bridge.aero import airframe_record, longitudinal_forces, stall_record
from fdm_bridge.airframe import environment_at, load_airframe
from fdm_bridge.jsbsim_plant import JSBSimFollower
from fdm_bridge.options import RealismOptions
from fdm_bridge.units import FT_TO_M, LBF_TO_N


def test_airframe_read_through_jsbsim_equals_the_xml(xml_airframe):
    """Coefficients and limits equal to the last bit; masses and lengths within 1e-7 relative.

    JSBSim stores mass and inertia in slugs, converted with its own rounded constants
    (2.20462 lb/kg and g = 32.174 ft/s^2): the kilograms it flies differ from the XML's by
    1.4e-8 relative.  The simplified plant reads them back through JSBSim, so it flies
    exactly JSBSim's numbers, not the XML's rounded ones.
    """
    jsb = load_airframe()
    assert jsb.coefficients == xml_airframe.coefficients
    for name in ("elevator_limit_rad", "thrust_min_n", "thrust_max_n"):
        assert getattr(jsb, name) == getattr(xml_airframe, name)
    for f in dataclasses.fields(jsb):
        if f.name in ("name", "coefficients", "elevator_limit_rad", "thrust_min_n", "thrust_max_n"):
            continue
        assert getattr(jsb, f.name) == pytest.approx(getattr(xml_airframe, f.name), rel=1e-7), f.name


def test_simplified_plant_flies_jsbsims_numbers():
    """The default simplified plant uses the airframe read through JSBSim, not a second copy."""
    from fdm_bridge import SimplifiedPlant

    assert SimplifiedPlant(1).airframe == load_airframe()


def test_environment_is_the_standard_atmosphere(isa_300m):
    """JSBSim's density at 300 m equals the ISA troposphere formula within 1e-5 relative."""
    env = environment_at(300.0)
    assert env.density_kg_m3 == pytest.approx(isa_300m.density_kg_m3, rel=1e-5)
    assert 9.77 < env.gravity_mps2 < 9.79  # equatorial apparent gravity, WGS84


@pytest.mark.parametrize("stall", [False, True])
def test_jsbsim_forces_equal_the_aero_model(stall):
    """At random states, JSBSim's lift, drag and pitching moment equal fdm_bridge.aero's (the
    simplified plant's).

    Tolerance 1e-9 relative: both evaluate the same expressions in float64, JSBSim in
    lbf and ft (conversions exact to ~1e-15) with density from the same atmosphere.
    """
    rng = np.random.default_rng(7)
    af = airframe_record(load_airframe())
    realism = RealismOptions(servo=False, thrust_lag=False, stall=stall)
    f = JSBSimFollower(realism=realism)
    s = f.session
    for _ in range(20):
        V, alpha, de = rng.uniform(20, 40), rng.uniform(-0.3, 0.7 if stall else 0.3), rng.uniform(-0.8, 0.8)
        f.set_initial_state(0.0, 300.0, V, 0.0, alpha, de, 10.0)
        rho = f.environment().density_kg_m3
        L, D, M = longitudinal_forces(V, alpha, 0.0, de, rho, af, stall_record(realism))
        assert s.get(P.AERO_LIFT_LBF) * LBF_TO_N == pytest.approx(L, rel=1e-9, abs=1e-9)
        assert s.get(P.AERO_DRAG_LBF) * LBF_TO_N == pytest.approx(D, rel=1e-9)
        assert s.get(P.AERO_PITCH_LBFFT) * LBF_TO_N * FT_TO_M == pytest.approx(M, rel=1e-9, abs=1e-9)
