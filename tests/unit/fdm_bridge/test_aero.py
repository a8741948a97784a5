"""The aerodynamic model (fdm_bridge.aero) against closed forms (Beard & McLain, ch. 4)."""

import numpy as np
import pytest

from fdm_bridge.aero import (
    LINEAR_LIFT,
    StallRecord,
    airframe_record,
    lift_coefficient_alpha,
    logistic,
    longitudinal_forces,
    pitch_effectiveness,
    stall_blend,
    stall_record,
)
from fdm_bridge.options import RealismOptions

STALL = StallRecord(enabled=True, rate=50.0, alpha0_rad=0.4712)


def test_stall_blend_matches_the_printed_formula():
    """The overflow-free form equals Beard & McLain's eq. (4.10) where the latter is finite (1e-12 abs)."""
    M, a0 = STALL.rate, STALL.alpha0_rad
    alpha = np.linspace(-1.0, 1.0, 401)
    printed = (1 + np.exp(-M * (alpha - a0)) + np.exp(M * (alpha + a0))) / (
        (1 + np.exp(-M * (alpha - a0))) * (1 + np.exp(M * (alpha + a0)))
    )
    np.testing.assert_allclose([stall_blend(a, M, a0) for a in alpha], printed, atol=1e-12)
    assert all(np.isfinite(stall_blend(a, M, a0)) for a in (-1e6, 1e6))


def test_logistic_never_overflows_to_nan():
    """1 / (1 + e^-x) in the tails is 0 or 1 (exactly), not NaN and not an OverflowError."""
    assert [logistic(x) for x in (-1e4, -800.0, 0.0, 800.0, 1e4)] == [0.0, 0.0, 0.5, 1.0, 1.0]
    x = np.linspace(-30.0, 30.0, 121)
    np.testing.assert_allclose([logistic(v) for v in x], 1.0 / (1.0 + np.exp(-x)), rtol=1e-14, atol=0.0)


def test_lift_stops_growing_past_stall(xml_airframe):
    """With stall, CL peaks near alpha_0 and falls after it; without, it is the straight line."""
    af = airframe_record(xml_airframe)
    alpha = np.linspace(0.0, 0.8, 801)
    cl = np.array([lift_coefficient_alpha(a, af, STALL) for a in alpha])
    M, a0 = STALL.rate, STALL.alpha0_rad
    peak = alpha[np.argmax(cl)]
    # sigma goes from 0.05 to 0.95 over a0 -+ 3/M: lift must peak inside that band, before a0 ...
    assert a0 - 4.0 / M <= peak <= a0
    # ... and never reach that peak again past a0 (the flat plate's 2 sin^2 cos is at most 0.77)
    assert cl[alpha >= a0].max() < cl.max() - 0.5
    # well past the transition the lift is the flat plate's (1 - sigma < 2.5e-3 beyond a0 + 6/M)
    tail = alpha >= a0 + 6.0 / M
    flat = 2.0 * np.sin(alpha[tail]) ** 2 * np.cos(alpha[tail])
    np.testing.assert_allclose(cl[tail], flat, atol=2.5e-3 * 3.0)  # |CL_lin - flat| < 3 there
    c = xml_airframe.coefficients
    np.testing.assert_allclose([lift_coefficient_alpha(a, af, LINEAR_LIFT) for a in alpha], c.CL0 + c.CL_alpha * alpha)
    # the flat plate is odd in alpha: past stall on the negative side the lift is negative
    assert lift_coefficient_alpha(-0.8, af, STALL) < -0.5


def test_forces_closed_form(xml_airframe):
    """L, D, M at one state against hand-written Beard & McLain expressions (1e-12 rel)."""
    af, c = xml_airframe, xml_airframe.coefficients
    V, alpha, q, de, rho = 27.0, 0.07, 0.3, -0.1, 1.2
    qbar_s = 0.5 * rho * V**2 * af.wing_area_m2
    L, D, M = longitudinal_forces(V, alpha, q, de, rho, airframe_record(af), LINEAR_LIFT)
    cl_lin = c.CL0 + c.CL_alpha * alpha
    assert L == pytest.approx(qbar_s * (cl_lin + c.CL_q * af.chord_m * q / (2 * V) + c.CL_de * de), rel=1e-12)
    AR = af.span_m**2 / af.wing_area_m2
    assert D == pytest.approx(qbar_s * (c.CD_p + cl_lin**2 / (np.pi * c.oswald_e * AR)), rel=1e-12)
    assert M == pytest.approx(
        qbar_s * af.chord_m * (c.Cm0 + c.Cm_alpha * alpha + c.Cm_q * af.chord_m * q / (2 * V) + c.Cm_de * de), rel=1e-12
    )


def test_stall_changes_lift_only(xml_airframe):
    """The stall blend moves the lift alone (drag and moment use the linear CL), by qbar S (CL - CL_lin)."""
    af = airframe_record(xml_airframe)
    V, alpha, q, de, rho = 30.0, 0.6, 0.1, 0.05, 1.2
    linear = longitudinal_forces(V, alpha, q, de, rho, af, LINEAR_LIFT)
    stalled = longitudinal_forces(V, alpha, q, de, rho, af, STALL)
    assert stalled[1:] == linear[1:]
    qbar_s = 0.5 * rho * V**2 * af.wing_area_m2
    cl_change = lift_coefficient_alpha(alpha, af, STALL) - lift_coefficient_alpha(alpha, af, LINEAR_LIFT)
    assert stalled[0] - linear[0] == pytest.approx(qbar_s * cl_change, rel=1e-12)


def test_records_carry_the_options(xml_airframe):
    """stall_record and airframe_record copy the numbers they are built from."""
    r = RealismOptions(stall=True, stall_rate=40.0, stall_alpha0_rad=0.3)
    assert stall_record(r) == StallRecord(enabled=True, rate=40.0, alpha0_rad=0.3)
    assert not stall_record(RealismOptions.off()).enabled
    af = airframe_record(xml_airframe)
    assert af.induced_drag_factor == xml_airframe.induced_drag_factor
    assert (af.mass_kg, af.Cm_de, af.thrust_max_n) == (
        xml_airframe.mass_kg,
        xml_airframe.coefficients.Cm_de,
        xml_airframe.thrust_max_n,
    )


def test_elevator_effectiveness_sign_and_size(xml_airframe):
    """Positive elevator pitches nose down; about -26 1/s^2 at 30 m/s near sea level (paper notes)."""
    b = pitch_effectiveness(30.0, 1.19, airframe_record(xml_airframe))
    assert -28.0 < b < -24.0
