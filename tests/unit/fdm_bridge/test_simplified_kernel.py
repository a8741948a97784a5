"""The simplified plant's kernels (fdm_bridge.simplified_kernel): the derivatives against eqs. (2)-(7)
written out, the RK4 against an independent ODE solver, and the compiled-loop interface
(``advance_period`` on ``compiled_step()``) against the plant's own advance.

Airframe from the XML, ISA atmosphere (conftest fixtures): no JSBSim.  Every test runs compiled and
with ``NUMBA_DISABLE_JIT=1``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fdm_bridge import trim_simplified
from fdm_bridge.aero import longitudinal_forces
from fdm_bridge.options import PlantRates, RealismOptions
from fdm_bridge.plant import STATE_DTYPE, STATE_FIELDS, InitialConditions, state_rows
from fdm_bridge.simplified import SimplifiedPlant
from fdm_bridge.simplified_kernel import FollowerState, advance_period, derivatives, integrate_period, simplified_record

RATES = PlantRates(100.0, 200.0)
STARTS = InitialConditions(
    x=[-8.0, -10.0, -12.0, -9.0], z=[-8.0, 4.0, 3.0, 12.0], V=[30.0, 26.0, 33.0, 30.0], gamma=[0.0, 0.05, -0.05, 0.02]
)
REALISMS = [
    RealismOptions.off(),
    RealismOptions(),
    RealismOptions(servo=True, thrust_lag=False, stall=True, servo_rate_limit_rad_s=2.0),
]
REALISM_IDS = ["off", "on", "servo-and-stall"]


@pytest.mark.parametrize("realism", REALISMS, ids=REALISM_IDS)
def test_derivatives_are_eqs_2_to_7(xml_airframe, isa_300m, realism):
    """At random states over the whole alpha range (past stall) and commands beyond the limits, the
    kernel's rates equal eqs. (2)-(7), the servo and the thrust lag written out here on aero's
    forces (1e-12 relative of each rate's scale: the same expressions, possibly reassociated)."""
    P = simplified_record(xml_airframe, isa_300m, realism)
    af, m, g = xml_airframe, xml_airframe.mass_kg, isa_300m.gravity_mps2
    rng = np.random.default_rng(3)
    for _ in range(200):
        s = FollowerState(
            x=rng.normal() * 10,
            z=rng.normal() * 5,
            V=rng.uniform(15.0, 45.0),
            gamma=rng.uniform(-0.5, 0.5),
            alpha=rng.uniform(-0.8, 0.8),
            q=rng.normal(),
            thrust=rng.uniform(0.0, 120.0),
            elevator=rng.uniform(-0.8, 0.8),
        )
        thrust_cmd, elevator_cmd = rng.uniform(-20.0, 140.0), rng.uniform(-1.0, 1.0)
        rates = derivatives(s, thrust_cmd, elevator_cmd, P)
        elevator_cmd = np.clip(elevator_cmd, -af.elevator_limit_rad, af.elevator_limit_rad)
        thrust_cmd = np.clip(thrust_cmd, af.thrust_min_n, af.thrust_max_n)
        elevator = s.elevator if realism.servo else elevator_cmd
        thrust = s.thrust if realism.thrust_lag else thrust_cmd
        L, D, M = longitudinal_forces(s.V, s.alpha, s.q, elevator, isa_300m.density_kg_m3, P.airframe, P.stall)
        gamma_dot = (L - m * g * np.cos(s.gamma) + thrust * np.sin(s.alpha)) / (m * s.V)
        expected = FollowerState(
            x=s.V * np.cos(s.gamma),
            z=s.V * np.sin(s.gamma),
            V=(thrust * np.cos(s.alpha) - D) / m - g * np.sin(s.gamma),
            gamma=gamma_dot,
            alpha=s.q - gamma_dot,
            q=M / af.iyy_kg_m2,
            thrust=(thrust_cmd - s.thrust) / realism.thrust_tau_s if realism.thrust_lag else 0.0,
            elevator=(
                np.clip(
                    (elevator_cmd - s.elevator) / realism.servo_tau_s,
                    -realism.servo_rate_limit_rad_s,
                    realism.servo_rate_limit_rad_s,
                )
                if realism.servo
                else 0.0
            ),
        )
        for name, got, want in zip(FollowerState._fields, rates, expected):
            scale = max(abs(want), abs(s.V * s.q), 1.0)
            assert abs(got - want) <= 1e-12 * scale, f"{name}: {got} != {want}"


def _flight(xml_airframe, isa_300m, realism):
    """A realistic 3 s flight of one follower from trim at 30 m/s: thrust +-20 N at 0.5 Hz and elevator
    +-0.05 rad at 1 Hz about trim, sampled and held at 100 Hz (the servo's rate limit never binds)."""
    P = simplified_record(xml_airframe, isa_300m, realism)
    t = trim_simplified(30.0, 0.0, 300.0, airframe=xml_airframe, environment=isa_300m, realism=realism)
    y0 = np.array(
        FollowerState(
            x=0.0, z=0.0, V=30.0, gamma=0.0, alpha=t.alpha_rad, q=0.0, thrust=t.thrust_n, elevator=t.elevator_rad
        )
    )
    dt = RATES.control_dt_s
    ticks = np.arange(300)
    thrust = t.thrust_n + 20.0 * np.sin(2 * np.pi * 0.5 * ticks * dt)
    elevator = t.elevator_rad + 0.05 * np.sin(2 * np.pi * 1.0 * ticks * dt)
    return P, y0, dt, thrust, elevator


def _reference(P, y0, dt, thrust, elevator):
    """The flight by scipy's DOP853 (rtol = atol = 1e-12), restarted at every control period (the
    commands jump there)."""
    y = y0.copy()
    for tc, ec in zip(thrust, elevator):

        def rates(t, s, tc=tc, ec=ec):
            return np.array(derivatives(FollowerState(*s), tc, ec, P))

        sol = solve_ivp(rates, (0.0, dt), y, method="DOP853", rtol=1e-12, atol=1e-12)
        assert sol.success
        y = sol.y[:, -1]
    return y


def _rk4(P, y0, dt, thrust, elevator, substeps):
    y = y0.copy().reshape(8, 1)
    for tc, ec in zip(thrust, elevator):
        integrate_period(y, np.array([tc]), np.array([ec]), P, dt / substeps, substeps)
    return y[:, 0]


@pytest.mark.parametrize("realism", REALISMS[:2], ids=REALISM_IDS[:2])
def test_rk4_is_fourth_order_against_solve_ivp(xml_airframe, isa_300m, realism):
    """The plant's RK4 against DOP853 on the same derivatives over a 3 s flight.

    Classic RK4's global error is C h^4: at the plant's FDM step (h = 5 ms, h^4 = 6e-10; the fastest
    modes are the servo at 20/s and the thrust lag at 10/s, C of order 10) the error is ~1e-8 of
    each state's scale; the test allows 1e-7.  Halving h must divide the error by 2^4 = 16 (14..18
    allowed): a wrong stage or weight makes the method first to third order (ratio 2..8).  The
    reference's own error (rtol 1e-12: ~2e-14 of scale, against rtol 1e-13) is < 1e-3 of the RK4
    error at h/2 (7e-11 with the realism off).
    """
    P, y0, dt, thrust, elevator = _flight(xml_airframe, isa_300m, realism)
    reference = _reference(P, y0, dt, thrust, elevator)
    scale = np.maximum(np.abs(reference), 1.0)
    error = {
        substeps: np.max(np.abs(_rk4(P, y0, dt, thrust, elevator, substeps) - reference) / scale)
        for substeps in (RATES.substeps, 2 * RATES.substeps)
    }
    at_h, at_half_h = error[RATES.substeps], error[2 * RATES.substeps]
    print(
        f"RK4 error at h = {RATES.fdm_dt_s * 1e3:g} ms: {at_h:.2e}, at h/2: {at_half_h:.2e}, "
        f"ratio {at_h / at_half_h:.2f}"
    )
    assert at_h < 1e-7
    assert 14.0 < at_h / at_half_h < 18.0


@pytest.mark.parametrize("realism", REALISMS, ids=REALISM_IDS)
def test_advance_period_equals_advance_and_read_state(xml_airframe, isa_300m, realism):
    """The compiled loop's step (advance_period on compiled_step(), commands as columns of a record
    array, the state into a plant-state record array) flies the plant exactly as advance + read_state:
    bit for bit, tick after tick, with commands that sweep, step beyond the limits (clipping), hit
    the servo's rate limit and pitch past the stall angle; and the plant's own state() follows."""
    reference, fused = (
        SimplifiedPlant(4, 300.0, RATES, realism, airframe=xml_airframe, environment=isa_300m) for _ in range(2)
    )
    step = fused.compiled_step()  # taken before the reset: the reset writes into the same y
    start = reference.reset(STARTS)
    fused.reset(STARTS)
    commands = np.zeros(
        4, dtype=[("thrust_cmd_n", np.float64), ("other", np.float64), ("elevator_cmd_rad", np.float64)]
    )
    fused_state = np.zeros(4, STATE_DTYPE)
    reference_rows = np.empty((8, 4))
    phase = np.arange(4)
    for k in range(400):
        thrust = start.thrust_n + 40.0 * np.sin(0.05 * k + phase) + (300.0 if 100 <= k < 110 else 0.0)
        elevator = start.elevator_rad + 0.3 * np.sin(0.1 * k + phase)
        if 200 <= k < 260:
            elevator = np.full(4, -1.5)  # beyond the limit, nose up hard: alpha well past stall
        reference.advance(thrust, elevator)
        reference.read_state(reference_rows)
        commands["thrust_cmd_n"], commands["elevator_cmd_rad"] = thrust, elevator
        advance_period(
            step, commands["thrust_cmd_n"], commands["elevator_cmd_rad"], np.zeros(4), state_rows(fused_state)
        )
        assert np.array_equal(state_rows(fused_state), reference_rows), f"tick {k}"
    fused.advanced_externally(400, commands["thrust_cmd_n"], commands["elevator_cmd_rad"])
    a, b = reference.state(), fused.state()
    assert a.t_s == b.t_s == pytest.approx(4.0)
    for name in STATE_FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.all(np.isfinite(reference_rows))
    if realism.stall:
        assert np.max(np.abs(reference_rows[STATE_FIELDS.index("alpha")])) > realism.stall_alpha0_rad


def test_state_reports_the_acting_inputs(xml_airframe, isa_300m):
    """Without servo and thrust lag the state's thrust and elevator are the commands clipped to the
    limits; with them, the lagged values (which start at trim and move toward the clipped command)."""
    af = xml_airframe
    off, on = (
        SimplifiedPlant(1, 300.0, RATES, r, airframe=af, environment=isa_300m)
        for r in (RealismOptions.off(), RealismOptions(stall=False))
    )
    ic = InitialConditions(x=[0.0], z=[0.0], V=[30.0], gamma=[0.0])
    start = off.reset(ic)
    on.reset(ic)
    s_off, s_on = (p.step([af.thrust_max_n + 50.0], [-2.0]) for p in (off, on))
    assert (s_off.thrust_n[0], s_off.elevator_rad[0]) == (af.thrust_max_n, -af.elevator_limit_rad)
    assert start.thrust_n[0] < s_on.thrust_n[0] < af.thrust_max_n
    assert -af.elevator_limit_rad < s_on.elevator_rad[0] < start.elevator_rad[0]
