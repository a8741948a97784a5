"""Straight-flight trim on either plant: solve for alpha, elevator and thrust.

For a given airspeed V, flight-path angle gamma and altitude, a trim is the
(alpha, elevator, thrust) with q = 0 that makes V_dot = 0, gamma_dot = 0 and
q_dot = 0.  On the simplified plant the residuals are eqs. (3), (5), (7); on
JSBSim they are JSBSim's own body accelerations (u_dot, w_dot, q_dot) after
``run_ic`` at that state, so each plant is trimmed on its own physics.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import root

from aircraft import DEFAULT_AIRCRAFT
from controller.errors import ConfigError
from fdm_bridge.airframe import Airframe, Environment, environment_at, load_airframe
from fdm_bridge.errors import TrimError
from fdm_bridge.options import RealismOptions
from fdm_bridge.simplified_kernel import FollowerState, derivatives, simplified_record

_GUESS = np.array([0.05, -0.05, 15.0])  # alpha [rad], elevator [rad], thrust [N]


@dataclass(frozen=True)
class TrimResult:
    """A trimmed straight flight; elevator in the standard convention (+ trailing edge down)."""

    plant: str
    airspeed_mps: float
    altitude_m: float
    gamma_rad: float
    density_kg_m3: float
    gravity_mps2: float
    alpha_rad: float
    elevator_rad: float
    thrust_n: float
    theta_rad: float
    residual_V_dot_mps2: float
    residual_gamma_dot_rad_s: float
    residual_q_dot_rad_s2: float

    def as_dict(self) -> dict:
        return asdict(self)


MAX_TRIM_AIRSPEED_MPS = 150.0
"""Fastest airspeed a trim is asked for [m/s]: three times the envelope's 50 m/s; the airframe's
aerodynamic tables are low-speed (no compressibility)."""


def _check_request(V: float, gamma: float, altitude_m: float) -> None:
    if not (np.isfinite(V) and 0.0 < V <= MAX_TRIM_AIRSPEED_MPS):
        raise ConfigError(f"airspeed = {V!r} m/s: must be a number in (0, {MAX_TRIM_AIRSPEED_MPS:g}]")
    if not (np.isfinite(gamma) and abs(gamma) < 0.5 * np.pi):
        raise ConfigError(f"gamma = {gamma!r} rad: must be finite with |gamma| < pi/2")
    if not (np.isfinite(altitude_m) and -400.0 <= altitude_m <= 20000.0):
        raise ConfigError(f"altitude = {altitude_m!r} m: must be in [-400, 20000]")


def _solve(
    residual, V: float, airframe: Airframe, realism: RealismOptions, what: str, guess: np.ndarray = _GUESS
) -> np.ndarray:
    sol = root(residual, guess, method="hybr", options={"xtol": 1e-13})
    alpha, elevator, thrust = sol.x
    limit_el = airframe.elevator_limit_rad
    stall_alpha = realism.stall_alpha0_rad if realism.stall else None
    # Judged by the residual, not by the solver's own flag: JSBSim's accelerations carry a ~1e-9
    # floor (rounding through ft/slug) that can stop hybr short of xtol while the trim is found.
    worst = float(np.max(np.abs(residual(sol.x)))) if np.all(np.isfinite(sol.x)) else math.inf
    if not worst <= 1e-6:  # NaN counts as failed
        reason = " ".join(str(sol.message).split())
        if stall_alpha is not None:
            reason = (
                f"stall limit hit (no angle of attack below the stall angle "
                f"{stall_alpha:.4f} rad gives enough lift; solver: {reason})"
            )
        raise TrimError(f"no trim at V = {V:g} m/s on the {what} plant: {reason}")
    if stall_alpha is not None and abs(alpha) >= stall_alpha:
        raise TrimError(
            f"no trim at V = {V:g} m/s: stall limit hit (alpha {alpha:.4f} rad beyond {stall_alpha:.4f} rad)"
        )
    if abs(elevator) >= limit_el:
        raise TrimError(
            f"no trim at V = {V:g} m/s: elevator limit hit (needs {elevator:.4f} rad, limit +-{limit_el:g} rad)"
        )
    if thrust >= airframe.thrust_max_n:
        raise TrimError(
            f"no trim at V = {V:g} m/s: thrust limit hit (needs {thrust:.2f} N, maximum {airframe.thrust_max_n:g} N)"
        )
    if thrust <= airframe.thrust_min_n:
        raise TrimError(
            f"no trim at V = {V:g} m/s: thrust limit hit "
            f"(needs {thrust:.2f} N, minimum {airframe.thrust_min_n:g} N; the aircraft "
            f"would have to brake)"
        )
    return sol.x


def simplified_accelerations(
    alpha, elevator, thrust, V, gamma, q, airframe: Airframe, environment: Environment, realism: RealismOptions
):
    """(V_dot, gamma_dot, q_dot) of eqs. (3), (5), (7) at one state, [m/s^2], [rad/s], [rad/s^2].

    The simplified plant's own derivatives (:func:`fdm_bridge.simplified_kernel.derivatives`), with
    ``thrust`` [N] and ``elevator`` [rad] the values acting: the record has servo and thrust lag on,
    so the kernel reads them from the state as given, not clipped to the limits (the trim judges
    the limits itself)."""
    P = simplified_record(airframe, environment, realism)._replace(servo=True, thrust_lag=True)
    thrust, elevator = float(thrust), float(elevator)
    s = FollowerState(
        x=0.0, z=0.0, V=float(V), gamma=float(gamma), alpha=float(alpha), q=float(q), thrust=thrust, elevator=elevator
    )
    rates = derivatives(s, thrust, elevator, P)
    return rates.V, rates.gamma, rates.q


def trim_simplified(
    V: float,
    gamma: float = 0.0,
    altitude_m: float = 300.0,
    *,
    airframe: Airframe | None = None,
    environment: Environment | None = None,
    realism: RealismOptions = RealismOptions.off(),
    aircraft: str = DEFAULT_AIRCRAFT,
) -> TrimResult:
    """Trim eqs. (2)-(7) at airspeed V [m/s], flight-path angle gamma [rad], altitude [m]."""
    V, gamma, altitude_m = float(V), float(gamma), float(altitude_m)
    _check_request(V, gamma, altitude_m)
    airframe = airframe if airframe is not None else load_airframe(aircraft)
    environment = environment if environment is not None else environment_at(altitude_m, aircraft)

    def residual(u):
        V_dot, gamma_dot, q_dot = simplified_accelerations(
            u[0], u[1], u[2], V, gamma, 0.0, airframe, environment, realism
        )
        return np.array([V_dot, V * gamma_dot, q_dot])

    alpha, elevator, thrust = _solve(residual, V, airframe, realism, "simplified")
    V_dot, gamma_dot, q_dot = simplified_accelerations(
        alpha, elevator, thrust, V, gamma, 0.0, airframe, environment, realism
    )
    return TrimResult(
        plant="simplified",
        airspeed_mps=V,
        altitude_m=altitude_m,
        gamma_rad=gamma,
        density_kg_m3=environment.density_kg_m3,
        gravity_mps2=environment.gravity_mps2,
        alpha_rad=float(alpha),
        elevator_rad=float(elevator),
        thrust_n=float(thrust),
        theta_rad=float(alpha + gamma),
        residual_V_dot_mps2=float(V_dot),
        residual_gamma_dot_rad_s=float(gamma_dot),
        residual_q_dot_rad_s2=float(q_dot),
    )


def trim_jsbsim(
    V: float,
    gamma: float = 0.0,
    altitude_m: float = 300.0,
    *,
    realism: RealismOptions = RealismOptions(),
    aircraft: str = DEFAULT_AIRCRAFT,
    session=None,
) -> TrimResult:
    """Trim the JSBSim aircraft on its own accelerations (see module docstring)."""
    from fdm_bridge.jsbsim_plant import JSBSimFollower

    V, gamma, altitude_m = float(V), float(gamma), float(altitude_m)
    _check_request(V, gamma, altitude_m)
    airframe = load_airframe(aircraft)
    follower = session if session is not None else JSBSimFollower(aircraft, realism=realism)

    def accelerations(u):
        follower.set_initial_state(
            x0=0.0, altitude_m=altitude_m, V=V, gamma=gamma, alpha=u[0], elevator=u[1], thrust=u[2]
        )
        return follower.wind_axis_accelerations()

    def residual(u):
        V_dot, gamma_dot, q_dot = accelerations(u)
        return np.array([V_dot, V * gamma_dot, q_dot])

    # Start from the simplified plant's trim (the two agree to ~1e-9): from a generic guess the
    # solver can wander past the stall angle, where lift falls and it loses its way.
    try:
        s = trim_simplified(V, gamma, altitude_m, airframe=airframe, realism=realism, aircraft=aircraft)
        guess = np.array([s.alpha_rad, s.elevator_rad, s.thrust_n])
    except TrimError:
        guess = _GUESS
    alpha, elevator, thrust = _solve(residual, V, airframe, realism, "jsbsim", guess)
    V_dot, gamma_dot, q_dot = accelerations((alpha, elevator, thrust))
    env = follower.environment()
    return TrimResult(
        plant="jsbsim",
        airspeed_mps=V,
        altitude_m=altitude_m,
        gamma_rad=gamma,
        density_kg_m3=env.density_kg_m3,
        gravity_mps2=env.gravity_mps2,
        alpha_rad=float(alpha),
        elevator_rad=float(elevator),
        thrust_n=float(thrust),
        theta_rad=float(follower.theta_rad()),
        residual_V_dot_mps2=float(V_dot),
        residual_gamma_dot_rad_s=float(gamma_dot),
        residual_q_dot_rad_s2=float(q_dot),
    )
