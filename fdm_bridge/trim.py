"""Straight-flight trim, what every plant's trim shares: the request's check, the solver and its verdict, the result.

For a given airspeed V, flight-path angle gamma and altitude, a trim is the
(alpha, elevator, thrust) with q = 0 that makes V_dot = 0, gamma_dot = 0 and
q_dot = 0.  On the simplified plant the residuals are eqs. (3), (5), (7); on
JSBSim they are JSBSim's own body accelerations (u_dot, w_dot, q_dot) after
``run_ic`` at that state, so each plant is trimmed on its own physics.

Each plant's trim lives in its own module and is registered with the plant
(:func:`fdm_bridge.simplified.trim_simplified`, :func:`fdm_bridge.jsbsim_plant.trim_jsbsim`);
:func:`fdm_bridge.registry.trim` trims a plant by its name.  This module imports no plant.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import root

from controller.errors import ConfigError
from fdm_bridge.airframe import Airframe, Environment
from fdm_bridge.errors import TrimError
from fdm_bridge.options import RealismOptions

__all__ = ["TrimResult", "MAX_TRIM_AIRSPEED_MPS", "DEFAULT_GUESS", "check_trim_request", "solve_trim"]

DEFAULT_GUESS = np.array([0.05, -0.05, 15.0])
"""Where the solver starts unless told: alpha [rad], elevator [rad], thrust [N]."""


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

    @classmethod
    def solved(
        cls,
        plant: str,
        flight: tuple[float, float, float],
        environment: Environment,
        inputs: tuple[float, float, float],
        theta_rad: float,
        residuals: tuple[float, float, float],
    ) -> TrimResult:
        """The result of a solved trim: ``flight`` (V [m/s], altitude [m], gamma [rad]), ``inputs`` (alpha [rad],
        elevator [rad], thrust [N]) and the accelerations left at them (V_dot, gamma_dot, q_dot)."""
        (V, altitude_m, gamma), (alpha, elevator, thrust), (V_dot, gamma_dot, q_dot) = flight, inputs, residuals
        return cls(
            plant=plant,
            airspeed_mps=float(V),
            altitude_m=float(altitude_m),
            gamma_rad=float(gamma),
            density_kg_m3=environment.density_kg_m3,
            gravity_mps2=environment.gravity_mps2,
            alpha_rad=float(alpha),
            elevator_rad=float(elevator),
            thrust_n=float(thrust),
            theta_rad=float(theta_rad),
            residual_V_dot_mps2=float(V_dot),
            residual_gamma_dot_rad_s=float(gamma_dot),
            residual_q_dot_rad_s2=float(q_dot),
        )


MAX_TRIM_AIRSPEED_MPS = 150.0
"""Fastest airspeed a trim is asked for [m/s]: three times the envelope's 50 m/s; the airframe's
aerodynamic tables are low-speed (no compressibility)."""


def check_trim_request(V: float, gamma: float, altitude_m: float) -> None:
    """A one-line ConfigError unless the airspeed, the flight-path angle and the altitude can be trimmed for."""
    if not (np.isfinite(V) and 0.0 < V <= MAX_TRIM_AIRSPEED_MPS):
        raise ConfigError(f"airspeed = {V!r} m/s: must be a number in (0, {MAX_TRIM_AIRSPEED_MPS:g}]")
    if not (np.isfinite(gamma) and abs(gamma) < 0.5 * np.pi):
        raise ConfigError(f"gamma = {gamma!r} rad: must be finite with |gamma| < pi/2")
    if not (np.isfinite(altitude_m) and -400.0 <= altitude_m <= 20000.0):
        raise ConfigError(f"altitude = {altitude_m!r} m: must be in [-400, 20000]")


def solve_trim(
    residual, V: float, airframe: Airframe, realism: RealismOptions, what: str, guess: np.ndarray = DEFAULT_GUESS
) -> np.ndarray:
    """(alpha, elevator, thrust) with ``residual`` (V_dot, V gamma_dot, q_dot) zero, from ``guess``; a TrimError
    naming the limit (stall, elevator, thrust) if there is none on the ``what`` plant."""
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
