"""The 3-D simplified model (fdm_bridge.simplified_3d) against the 2-D kernel and the coordinated turn's closed forms.

Airframe parsed from the XML, ISA at 300 m (no JSBSim).  Runs with the JIT on and with NUMBA_DISABLE_JIT=1.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from controller.errors import ConfigError
from fdm_bridge import trim_simplified
from fdm_bridge.options import RealismOptions
from fdm_bridge.simplified_3d import (
    DEFAULT_BANK_LIMIT_RAD,
    DEFAULT_ROLL_TAU_S,
    FollowerState3D,
    Inputs3D,
    derivatives_3d,
    planar_state,
    rk4_step_3d,
    simplified_3d_record,
    trim_coordinated_turn,
)
from fdm_bridge.simplified_kernel import FollowerState, derivatives, rk4_step

EPS = np.finfo(float).eps
REALISMS = [RealismOptions.off(), RealismOptions()]  # the paper's model; servo, thrust lag and stall on


def turn(xml_airframe, env, **kw):
    return trim_coordinated_turn(30.0, airframe=xml_airframe, environment=env, **kw)


@pytest.mark.parametrize("realism", REALISMS, ids=["paper", "realism"])
def test_wings_level_is_the_2d_kernel_bit_for_bit(xml_airframe, isa_300m, realism):
    """phi = 0, any chi: V, gamma, z, alpha, q, thrust, elevator rates equal the 2-D kernel's bit for bit, x_dot
    and y_dot are its x_dot times cos(chi), sin(chi) bit for bit, chi_dot = 0 (cos 0 = 1, sin 0 = 0 exactly and
    (5') keeps the 2-D order of operations); rotated back by chi the horizontal rate is the 2-D x_dot to 2 eps
    relative (x cos + y sin: two roundings of products and one of the sum, cos^2 + sin^2 = 1 to 1 ulp)."""
    P = simplified_3d_record(xml_airframe, isa_300m, realism)
    rng = np.random.default_rng(20261224)
    for _ in range(200):
        s = FollowerState3D(
            x=rng.uniform(-1e3, 1e3), y=rng.uniform(-1e3, 1e3), z=rng.uniform(-100, 100), V=rng.uniform(15, 45),
            gamma=rng.uniform(-0.3, 0.3), chi=rng.uniform(-math.pi, math.pi), alpha=rng.uniform(-0.2, 0.3),
            q=rng.uniform(-0.5, 0.5), phi=0.0, thrust=rng.uniform(0, 120), elevator=rng.uniform(-0.5, 0.5),
        )  # fmt: skip
        u = Inputs3D(rng.uniform(-10, 130), rng.uniform(-1.0, 1.0), 0.0)  # beyond the limits too: the clips
        d3 = derivatives_3d(s, u, P)
        d2 = derivatives(planar_state(s), u.thrust, u.elevator, P.plant)
        assert (d3.z, d3.V, d3.gamma, d3.alpha, d3.q, d3.thrust, d3.elevator) == (
            d2.z, d2.V, d2.gamma, d2.alpha, d2.q, d2.thrust, d2.elevator
        )  # fmt: skip
        assert d3.x == d2.x * math.cos(s.chi) and d3.y == d2.x * math.sin(s.chi)
        assert d3.chi == 0.0 and d3.phi == 0.0
        along = d3.x * math.cos(s.chi) + d3.y * math.sin(s.chi)
        across = -d3.x * math.sin(s.chi) + d3.y * math.cos(s.chi)
        assert abs(along - d2.x) <= 2 * EPS * abs(d2.x) and abs(across) <= 2 * EPS * abs(d2.x)


@pytest.mark.parametrize("realism", REALISMS, ids=["paper", "realism"])
def test_wings_level_on_course_zero_flies_the_2d_trajectory_bit_for_bit(xml_airframe, isa_300m, realism):
    """3 s of an elevator doublet and a thrust step from the straight trim, RK4 at 5 ms, wings level (phi_c = 0) on
    course 0: x, z, V, gamma, alpha, q, thrust, elevator equal the 2-D kernel's rk4_step bit for bit at every
    step (the same derivatives, the same RK4 sums), y and chi stay exactly 0."""
    P = simplified_3d_record(xml_airframe, isa_300m, realism)
    t = trim_simplified(30.0, 0.0, 300.0, airframe=xml_airframe, environment=isa_300m)
    s2 = FollowerState(0.0, 0.0, 30.0, 0.0, t.alpha_rad, 0.0, t.thrust_n, t.elevator_rad)
    s3 = FollowerState3D(0.0, 0.0, 0.0, 30.0, 0.0, 0.0, t.alpha_rad, 0.0, 0.0, t.thrust_n, t.elevator_rad)
    for k in range(600):
        doublet = 0.05 if k < 100 else (-0.05 if k < 200 else 0.0)
        thrust, elevator = t.thrust_n + (5.0 if k >= 300 else 0.0), t.elevator_rad + doublet
        s2 = rk4_step(s2, thrust, elevator, P.plant, 0.005)
        s3 = rk4_step_3d(s3, Inputs3D(thrust, elevator, 0.0), P, 0.005)
        assert planar_state(s3) == s2 and s3.y == 0.0 and s3.chi == 0.0 and s3.phi == 0.0
    assert abs(s2.q) > 1e-3  # the doublet moved the aircraft: the comparison is not of a standing state


@pytest.mark.parametrize("direction, sign", [("right", 1.0), ("left", -1.0)])
@pytest.mark.parametrize("radius", [131.5, 250.0, 600.0])
def test_level_turn_closed_forms(xml_airframe, isa_300m, direction, sign, radius):
    """Level turn asked by radius: tan(phi) = V^2 / (g R), n = (L + T sin alpha) / (m g) = 1 / cos(phi), the lift
    alone L / (m g) = 1 / cos(phi) - T sin(alpha) / (m g), chi_dot = -g tan(phi) / V (right: phi > 0, chi
    decreasing; left: the mirror), each to 1e-12 relative: the residuals the solver leaves are below 1e-15 in
    V gamma_dot and chi_dot (hybr to xtol 1e-13, brentq to 1e-15 rad), i.e. 1e-14 relative of g."""
    t = turn(xml_airframe, isa_300m, radius_m=radius, direction=direction)
    g, V, W = isa_300m.gravity_mps2, 30.0, xml_airframe.mass_kg * isa_300m.gravity_mps2
    assert abs(t.residual_V_dot_mps2) < 1e-12 and abs(t.residual_q_dot_rad_s2) < 1e-12
    assert abs(t.residual_gamma_dot_rad_s) < 1e-14 and abs(t.residual_chi_dot_rad_s) < 1e-14
    assert np.sign(t.bank_rad) == sign and np.sign(t.course_rate_rad_s) == -sign
    assert math.tan(abs(t.bank_rad)) == pytest.approx(V * V / (g * radius), rel=1e-12)
    assert t.radius_m == pytest.approx(radius, rel=1e-12)
    assert t.load_factor == pytest.approx(1.0 / math.cos(t.bank_rad), rel=1e-12)
    lift_only = 1.0 / math.cos(t.bank_rad) - t.thrust_n * math.sin(t.alpha_rad) / W
    assert t.lift_n / W == pytest.approx(lift_only, rel=1e-12)
    assert t.course_rate_rad_s == pytest.approx(-g * math.tan(t.bank_rad) / V, rel=1e-12)


def test_turn_by_bank_and_helix(xml_airframe, isa_300m):
    """Asked by its bank, a turn flies R = V^2 / (g tan(phi)); a climbing helix tan(phi) = V V_h / (g R) and
    n cos(phi) = cos(gamma) (1e-12 relative, as above); the left turn mirrors the right one exactly."""
    g = isa_300m.gravity_mps2
    b = turn(xml_airframe, isa_300m, bank_rad=0.5, direction="left")
    assert b.bank_rad == -0.5 and b.radius_m == pytest.approx(900.0 / (g * math.tan(0.5)), rel=1e-12)
    h = turn(xml_airframe, isa_300m, radius_m=200.0, climb_rate_mps=1.5)
    Vh = 30.0 * math.cos(h.gamma_rad)
    assert h.gamma_rad == pytest.approx(math.asin(1.5 / 30.0), rel=1e-15)
    assert math.tan(h.bank_rad) == pytest.approx(30.0 * Vh / (g * 200.0), rel=1e-12)
    assert h.load_factor * math.cos(h.bank_rad) == pytest.approx(math.cos(h.gamma_rad), rel=1e-12)
    r = turn(xml_airframe, isa_300m, bank_rad=0.5, direction="right")
    assert (r.alpha_rad, r.elevator_rad, r.thrust_n, r.bank_rad) == (b.alpha_rad, b.elevator_rad, b.thrust_n, 0.5)


def test_too_tight_a_turn_is_refused_in_one_line(xml_airframe, isa_300m):
    """R_min = V^2 / (g tan 35 deg) at 30 m/s: refused just below it (one line naming R_min), flown just above it;
    a bank beyond the limit is refused with the same R_min."""
    r_min = 900.0 / (isa_300m.gravity_mps2 * math.tan(DEFAULT_BANK_LIMIT_RAD))
    with pytest.raises(ConfigError) as refused:
        turn(xml_airframe, isa_300m, radius_m=0.9999 * r_min)
    message = str(refused.value)
    assert "\n" not in message and f"R_min = V V_h / (g tan(phi_max)) = {r_min:.1f} m" in message
    assert turn(xml_airframe, isa_300m, radius_m=1.0001 * r_min).bank_rad < DEFAULT_BANK_LIMIT_RAD
    with pytest.raises(ConfigError, match=f"bank_rad = 0.62: beyond the bank limit 35 deg.*{r_min:.1f} m"):
        turn(xml_airframe, isa_300m, bank_rad=0.62)
    with pytest.raises(ConfigError, match=r"bank_rad = -0.3: must be a number > 0 \(the magnitude"):
        turn(xml_airframe, isa_300m, bank_rad=-0.3)


def _rk4_flight(s, u, P, duration, steps):
    h = duration / steps
    for _ in range(steps):
        s = rk4_step_3d(s, u, P, h)
    return s


@pytest.mark.parametrize("direction", ["right", "left"])
def test_one_full_circle_closes(xml_airframe, isa_300m, direction):
    """From the turn's trim, RK4 at h = 2 pi / |chi_dot| / 10000 (5.2 ms, the FDM step) for one period: back at
    the start within 1e-6 m (RK4's truncation, (|chi_dot| h)^5 / 120 per step, is negligible; 10^4 rounded sums of
    a 250 m position make ~10^4 eps R = 6e-10 m, measured 1.1e-9 m: the bound leaves room for the trim's residuals
    exciting the phugoid), at the same altitude within 1e-6 m (measured 3e-12 m),
    V, gamma, alpha, bank unchanged to 1e-9, the course turned by -+2 pi to 1e-9 rad; halfway, the circle's far
    side 2 R across (to 1e-6 m) on the side the turn goes (right: y < 0)."""
    t = turn(xml_airframe, isa_300m, radius_m=250.0, direction=direction)
    P = simplified_3d_record(xml_airframe, isa_300m, RealismOptions.off())
    period = 2.0 * math.pi / abs(t.course_rate_rad_s)
    start = t.state()
    half = _rk4_flight(start, t.inputs(), P, 0.5 * period, 5000)
    side = -1.0 if direction == "right" else 1.0
    assert abs(half.x) < 1e-6 and half.y == pytest.approx(side * 2.0 * 250.0, abs=1e-6)
    end = _rk4_flight(half, t.inputs(), P, 0.5 * period, 5000)
    print(f"{direction}: closure {math.hypot(end.x, end.y):.2e} m, altitude {end.z:.2e} m")
    assert math.hypot(end.x - start.x, end.y - start.y) < 1e-6 and abs(end.z - start.z) < 1e-6
    assert end.chi == pytest.approx(-side * -2.0 * math.pi, abs=1e-9)
    for name in ("V", "gamma", "alpha", "phi"):
        assert getattr(end, name) == pytest.approx(getattr(start, name), abs=1e-9)


def _turn_thrust_closed_form(airframe, env, V, n):
    """The level-turn thrust from the coefficients alone (not the kernel): the body pitches at the turn's
    q_w = g sin(phi)^2 / (V cos(phi)) = g (n - 1 / n) / V (n = 1 / cos(phi)), q_hat = c q_w / (2 V); M = 0 gives the
    elevator delta = -(Cm0 + Cm_alpha alpha + Cm_q q_hat) / Cm_de, the drag polar D = qS (CD_p + k (CL0 +
    CL_alpha alpha)^2) and T = D / cos(alpha); the normal balance qS (CL0 + CL_alpha alpha + CL_q q_hat + CL_de
    delta) + D tan(alpha) = n m g is then one equation in alpha, solved here by bisection to 1e-15 rad."""
    c, k = airframe.coefficients, airframe.induced_drag_factor
    qS = 0.5 * env.density_kg_m3 * V * V * airframe.wing_area_m2
    W = airframe.mass_kg * env.gravity_mps2
    q_hat = airframe.chord_m * env.gravity_mps2 * (n - 1.0 / n) / V / (2.0 * V)

    def drag(a):
        return qS * (c.CD_p + k * (c.CL0 + c.CL_alpha * a) ** 2)

    def normal(a):
        delta = -(c.Cm0 + c.Cm_alpha * a + c.Cm_q * q_hat) / c.Cm_de
        return qS * (c.CL0 + c.CL_alpha * a + c.CL_q * q_hat + c.CL_de * delta) + drag(a) * math.tan(a) - n * W

    alpha = brentq(normal, -0.2, 0.4, xtol=1e-15)
    return drag(alpha) / math.cos(alpha), qS, drag(alpha) - qS * c.CD_p


def test_turn_thrust_grows_with_the_induced_drag(xml_airframe, isa_300m):
    """The turn's thrust exceeds the straight trim's and equals the closed form at its n = 1 / cos(phi) to 1e-9
    relative (the bisection's alpha to 1e-15 rad and the solver's residuals make ~1e-13); the induced drag's share
    grows like n^2 within 2 % (CL_lin = CL0 + CL_alpha alpha is not proportional to n: the elevator's lift and the
    thrust's normal part take some of it; measured 0.8 % at R_min, 0.3 % at 250 m)."""
    straight = trim_simplified(30.0, 0.0, 300.0, airframe=xml_airframe, environment=isa_300m)
    for radius in (131.5, 250.0, 600.0):
        t = turn(xml_airframe, isa_300m, radius_m=radius)
        n = 1.0 / math.cos(t.bank_rad)
        closed, _, induced = _turn_thrust_closed_form(xml_airframe, isa_300m, 30.0, n)
        assert t.thrust_n > straight.thrust_n
        assert t.thrust_n == pytest.approx(closed, rel=1e-9)
        assert _turn_thrust_closed_form(xml_airframe, isa_300m, 30.0, 1.0)[0] == pytest.approx(
            straight.thrust_n, rel=1e-9
        )
        induced_straight = _turn_thrust_closed_form(xml_airframe, isa_300m, 30.0, 1.0)[2]
        print(f"R = {radius}: induced drag ratio / n^2 = {induced / induced_straight / n**2:.4f}")
        assert induced / induced_straight == pytest.approx(n * n, rel=0.02)


@pytest.mark.parametrize("tau", [DEFAULT_ROLL_TAU_S, 0.5])
def test_bank_step_is_first_order(xml_airframe, isa_300m, tau):
    """A step of phi_c from wings level: phi(t) = phi_c (1 - exp(-t / tau_phi)) at t = 0.1 .. 2 s, to
    (t / tau) (h / tau)^4 / 120 |phi_c| + 1e-15 (RK4's per-step error on a linear mode, x^5 / 120 with x = h / tau,
    summed; h = 5 ms); a command beyond the limit settles on the limit (to 1e-9 rad after 25 tau: exp(-25) =
    1.4e-11)."""
    P = simplified_3d_record(xml_airframe, isa_300m, RealismOptions.off(), roll_tau_s=tau)
    straight = trim_simplified(30.0, 0.0, 300.0, airframe=xml_airframe, environment=isa_300m)
    s = FollowerState3D(0.0, 0.0, 0.0, 30.0, 0.0, 0.0, straight.alpha_rad, 0.0, 0.0, 0.0, 0.0)
    phi_c, h = 0.4, 0.005
    u = Inputs3D(straight.thrust_n, straight.elevator_rad, phi_c)
    for k in range(1, 401):
        s = rk4_step_3d(s, u, P, h)
        if k % 20 == 0:
            t = k * h
            bound = (t / tau) * (h / tau) ** 4 / 120.0 * phi_c + 1e-15
            assert abs(s.phi - phi_c * (1.0 - math.exp(-t / tau))) <= bound
    s = _rk4_flight(s._replace(phi=0.0), u._replace(bank=1.2), P, 25 * tau, 4000)
    assert s.phi == pytest.approx(DEFAULT_BANK_LIMIT_RAD, abs=1e-9)
