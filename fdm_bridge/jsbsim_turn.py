"""A steady coordinated turn of the JSBSim aircraft, trimmed by flying it.

The simplified plant's turn is trimmed by a root finder on its derivatives
(:func:`fdm_bridge.simplified_3d.trim_coordinated_turn`).  The JSBSim aircraft is trimmed in its turn the way a pilot
trims one: one follower, hold off and the XML's inner lateral loops flying the bank command (roll PD, turn
coordinator: sideslip to zero), and a longitudinal hold of this module's own holding the start's altitude and
airspeed with integral action (pitch attitude from the height error and its integral and the climb rate, elevator
from the pitch error with pitch-rate damping, thrust from the speed error and its integral), flown until steady,
then averaged over a window.  Why not JSBSim's own turn trim (FGTrim's ``tTurn``): it adjusts JSBSim's standard
``fcs/*-cmd-norm`` controls, which this aircraft's FCS does not read (its surfaces are the loops' or the hold's
output), and it would trim the aircraft without the loops that fly it in the testbed.

What is measured (:class:`FlownTurn`, SI, the testbed's frame and signs): the bank phi the loops settle on (the PD's
steady error leaves it below the command), the course rate chi_dot from the course's least-squares slope, the
ground-track radius R = V_h / |chi_dot|, the load factor n = (L + T sin(alpha)) / (m g) (the simplified trim's
definition: JSBSim's lift force plus the thrust's normal part), alpha, the elevator, the thrust, the aileron, the
rudder and the sideslip, each the window's mean, and the window's drift of height and speed (how steady it was).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from aircraft import DEFAULT_AIRCRAFT
from controller.errors import ConfigError
from fdm_bridge import properties as P
from fdm_bridge.airframe import load_airframe
from fdm_bridge.conventions import NOSE_UP_ELEVATOR_SIGN
from fdm_bridge.jsbsim_plant import JSBSimFollower, trim_jsbsim
from fdm_bridge.options import RealismOptions
from fdm_bridge.units import LBF_TO_N

__all__ = ["FlownTurn", "fly_coordinated_turn"]

CONTROL_DT_S = 0.01  #: the hold's period [s] (the plant's default control rate)
SUBSTEPS = 2  #: FDM steps per period (200 Hz, the plant's default)


@dataclass(frozen=True)
class FlownTurn:
    """A steady coordinated turn flown on JSBSim (module docstring), window means, SI."""

    airspeed_mps: float
    altitude_m: float
    bank_cmd_rad: float
    bank_rad: float  #: + right wing down
    course_rate_rad_s: float  #: < 0 in a right turn
    radius_m: float  #: V_h / |chi_dot|
    load_factor: float  #: (L + T sin(alpha)) / (m g)
    alpha_rad: float
    elevator_rad: float
    thrust_n: float
    aileron_rad: float
    rudder_rad: float
    beta_rad: float
    gravity_mps2: float  #: JSBSim's apparent gravity at the start
    height_drift_m: float  #: max |z - z_0| in the window
    speed_drift_mps: float  #: max |V - V_0| in the window

    def as_dict(self) -> dict:
        return asdict(self)


def fly_coordinated_turn(
    V: float,
    bank_rad: float,
    altitude_m: float = 300.0,
    *,
    realism: RealismOptions = RealismOptions(),
    aircraft: str = DEFAULT_AIRCRAFT,
    settle_s: float = 60.0,
    window_s: float = 20.0,
) -> FlownTurn:
    """Fly the JSBSim aircraft from its straight trim at V [m/s] and ``altitude_m`` [m] into a turn at the bank
    command ``bank_rad`` [rad] (+ right) for ``settle_s`` [s], holding the altitude and the airspeed, and average
    the last ``window_s`` [s] (module docstring)."""
    if not (math.isfinite(bank_rad) and 0.0 < abs(bank_rad) < 0.5 * math.pi):
        raise ConfigError(f"bank_rad = {bank_rad!r}: must be a bank in (-pi/2, pi/2), not 0")
    if not (math.isfinite(window_s) and 0.0 < window_s < settle_s):
        raise ConfigError(f"window_s = {window_s!r}: must be in (0, settle_s = {settle_s!r}) s")
    f = JSBSimFollower(aircraft, realism, dt_s=CONTROL_DT_S / SUBSTEPS)
    trim = trim_jsbsim(V, 0.0, altitude_m, realism=realism, aircraft=aircraft, session=f)
    mass_kg, g = load_airframe(aircraft).mass_kg, trim.gravity_mps2
    f.set_lateral(bank_rad)
    f.set_initial_state(0.0, altitude_m, V, 0.0, trim.alpha_rad, trim.elevator_rad, trim.thrust_n)
    n_ticks = round(settle_s / CONTROL_DT_S)
    window = round(window_s / CONTROL_DT_S)
    rows = np.empty((window, 12))
    height_integral = speed_integral = 0.0
    for k in range(n_ticks):
        _, z, speed, gamma, alpha, q, thrust, elevator = f.read(altitude_m)
        height_integral += -z * CONTROL_DT_S
        speed_integral += (V - speed) * CONTROL_DT_S
        theta_c = trim.theta_rad + 0.05 * (-z) + 0.01 * height_integral - 0.1 * speed * math.sin(gamma)
        elevator_cmd = trim.elevator_rad + NOSE_UP_ELEVATOR_SIGN * (2.0 * (theta_c - f.theta_rad()) - 0.3 * q)
        thrust_cmd = trim.thrust_n + 5.0 * (V - speed) + 1.0 * speed_integral
        f.command(thrust_cmd, elevator_cmd)
        for _ in range(SUBSTEPS):
            f.session.run()
        j = k - (n_ticks - window)
        if j >= 0:
            _, z, speed, gamma, alpha, q, thrust, elevator = f.read(altitude_m)
            lat = f.read_lateral(altitude_m)
            lift = f.session.get(P.AERO_LIFT_LBF) * LBF_TO_N
            rows[j] = (
                (k + 1) * CONTROL_DT_S, z, speed, lat.phi_rad, lat.course_rad, alpha, elevator, thrust,
                lat.aileron_rad, lat.rudder_rad, lat.beta_rad, (lift + thrust * math.sin(alpha)) / (mass_kg * g),
            )  # fmt: skip
    t, heights, speeds, phi, course = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], np.unwrap(rows[:, 4])
    rate = float(np.polyfit(t, course, 1)[0])
    V_mean = float(speeds.mean())
    return FlownTurn(
        airspeed_mps=V_mean,
        altitude_m=altitude_m,
        bank_cmd_rad=float(bank_rad),
        bank_rad=float(phi.mean()),
        course_rate_rad_s=rate,
        radius_m=V_mean / abs(rate),
        load_factor=float(rows[:, 11].mean()),
        alpha_rad=float(rows[:, 5].mean()),
        elevator_rad=float(rows[:, 6].mean()),
        thrust_n=float(rows[:, 7].mean()),
        aileron_rad=float(rows[:, 8].mean()),
        rudder_rad=float(rows[:, 9].mean()),
        beta_rad=float(rows[:, 10].mean()),
        gravity_mps2=g,
        height_drift_m=float(np.abs(heights).max()),
        speed_drift_mps=float(np.abs(speeds - V).max()),
    )
