"""The simplified plant's physics and integrator, one follower at a time, compiled.

The paper's longitudinal model, eqs. (2)-(7), for one follower:

    x_dot     = V cos(gamma)                                   (2)
    V_dot     = (T cos(alpha) - D)/m - g sin(gamma)            (3)
    z_dot     = V sin(gamma)                                   (4)
    gamma_dot = (L - m g cos(gamma) + T sin(alpha)) / (m V)    (5)
    alpha_dot = q - gamma_dot                                  (6)
    q_dot     = M / Iyy                                        (7)

with L, D, M from :func:`fdm_bridge.aero.longitudinal_forces` and the commands clipped to the
airframe's limits (T_cmd in [T_min, T_max], delta_cmd in +-delta_max).  The realism options add

    servo:       delta_dot = clip((delta_cmd - delta) / tau_servo, +-rate_limit)
    thrust lag:  T_dot     = (T_cmd - T) / tau_thrust

and otherwise delta = delta_cmd, T = T_cmd (their state rows then stand still); the stall is
the blend inside the aerodynamics.  Integration: classic RK4 (k1 .. k4,
``s + (h/6)(k1 + 2 k2 + 2 k3 + k4)``) at the FDM step h, ``substeps`` steps per control period
with the commands held.

Wind (issue 13; only when the record's ``wind`` flag is set, otherwise the still-air kernels above
run untouched).  V and gamma stay air-relative; the wind W = (Wx, Wz) [m/s] (x forward, z up) moves
the ground track and its rate W' = (Wx', Wz') [m/s^2] enters as the frame's acceleration:

    x_dot     = V cos(gamma) + Wx(t)                                              (2w)
    z_dot     = V sin(gamma) + Wz(t)                                              (4w)
    V_dot     = (3) - (Wx' cos(gamma) + Wz' sin(gamma))                           (3w)
    gamma_dot = (5) + (Wx' sin(gamma) - Wz' cos(gamma)) / V                       (5w)
    alpha_dot = q - gamma_dot                                                     (6)

(the ground velocity V (cos, sin) + W has the rate of the forces alone: project
d/dt[V (cos gamma, sin gamma)] = F/m - W' on the path and on its normal).  Over a control period
from t_k the wind is the first-order hold W(t) = W_k + W'_k (t - t_k) read from
:attr:`SimplifiedStep.wind` (5, n) (rows :data:`fdm_bridge.plant.WIND_FIELDS`); each RK4 stage
takes W at its own time (k1 at t, k2 and k3 at t + h/2, k4 at t + h).  At the period's end the
kernel writes W_k + W'_k (substeps h) into the wind rows: the hold's value now, which is also the
next period's W unless the caller writes another.

Everything here is ``@jit`` (:func:`controller.jit.jit`; ``NUMBA_DISABLE_JIT=1`` runs the same
source as Python): :class:`fdm_bridge.simplified.SimplifiedPlant` advances and reads its state
through these functions, and the compiled closed loop (:mod:`testbed.flight.closed_loop`) calls
:func:`fdm_bridge.plant.advance_period` on the plant's :class:`SimplifiedStep`, which this module registers to be
:func:`advance_period` here, so both fly the same code.

State layout: ``y`` (8, n), one column per follower, rows in
:data:`fdm_bridge.plant.STATE_FIELDS` order (x, z, V, gamma, alpha, q, thrust_n, elevator_rad);
the thrust and elevator rows are the lagged thrust and the servo's elevator, integrated only
when the lag / the servo is on.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from controller.jit import jit, jit_inline
from controller.saturation_none import clip_to_interval
from fdm_bridge.aero import AirframeRecord, StallRecord, airframe_record, longitudinal_forces, stall_record
from fdm_bridge.airframe import Airframe, Environment
from fdm_bridge.options import RealismOptions
from fdm_bridge.plant import (
    Q_GUST_ROW,
    STATE_FIELDS,
    WX_RATE_ROW,
    WZ_RATE_ROW,
    held_wind,
    hold_wind,
    register_compiled_advance,
)

__all__ = [
    "FollowerState",
    "WindSample",
    "SimplifiedPlantRecord",
    "SimplifiedStep",
    "simplified_record",
    "Forces",
    "forces",
    "derivatives_of_forces",
    "derivatives",
    "rk4_step",
    "integrate_period",
    "wind_sample",
    "derivatives_in_wind",
    "rk4_step_in_wind",
    "integrate_period_in_wind",
    "read_state",
    "advance_period",
    "load_follower",
    "store_follower",
    "X_ROW",
    "Z_ROW",
    "V_ROW",
    "GAMMA_ROW",
    "ALPHA_ROW",
    "Q_ROW",
    "THRUST_ROW",
    "ELEVATOR_ROW",
]


class FollowerState(NamedTuple):
    """One follower's integrated state (or its time derivative), in STATE_FIELDS order."""

    x: float  #: forward position [m]
    z: float  #: altitude above the scenario origin [m]
    V: float  #: airspeed [m/s]
    gamma: float  #: flight-path angle [rad]
    alpha: float  #: angle of attack [rad]
    q: float  #: pitch rate [rad/s]
    thrust: float  #: lagged thrust [N] (the thrust lag's state)
    elevator: float  #: servo's elevator deflection [rad], + trailing edge down (the servo's state)


#: The rows of ``y`` (and of a read_state ``out``) by name.
X_ROW, Z_ROW, V_ROW, GAMMA_ROW, ALPHA_ROW, Q_ROW, THRUST_ROW, ELEVATOR_ROW = (
    STATE_FIELDS.index(name) for name in ("x", "z", "V", "gamma", "alpha", "q", "thrust_n", "elevator_rad")
)


class SimplifiedPlantRecord(NamedTuple):
    """The simplified plant's constants as the kernels read them (SI)."""

    airframe: AirframeRecord  #: mass, inertia, geometry, coefficients, input limits
    stall: StallRecord  #: the stall blend (``stall.enabled`` = realism.stall)
    density_kg_m3: float  #: air density at the scenario altitude (constant over the flight)
    gravity_mps2: float  #: apparent gravity there
    servo: bool  #: elevator servo on
    servo_tau_s: float  #: its time constant [s]
    servo_rate_limit_rad_s: float  #: its rate limit [rad/s]
    thrust_lag: bool  #: thrust lag on
    thrust_tau_s: float  #: its time constant [s]
    wind: bool = False  #: a wind acts (the wind kernels run; module docstring)


def simplified_record(
    airframe: Airframe, environment: Environment, realism: RealismOptions, wind: bool = False
) -> SimplifiedPlantRecord:
    """The record of a simplified plant flying ``airframe`` in ``environment`` with ``realism``
    (``wind``: with a wind, module docstring)."""
    return SimplifiedPlantRecord(
        airframe=airframe_record(airframe),
        stall=stall_record(realism),
        density_kg_m3=float(environment.density_kg_m3),
        gravity_mps2=float(environment.gravity_mps2),
        servo=bool(realism.servo),
        servo_tau_s=float(realism.servo_tau_s),
        servo_rate_limit_rad_s=float(realism.servo_rate_limit_rad_s),
        thrust_lag=bool(realism.thrust_lag),
        thrust_tau_s=float(realism.thrust_tau_s),
        wind=bool(wind),
    )


class SimplifiedStep(NamedTuple):
    """What :func:`advance_period` needs to hold the commands for one control period."""

    y: np.ndarray  #: (8, n) float64 the integrated state (module docstring), advanced in place
    params: SimplifiedPlantRecord
    h: float  #: FDM step [s]
    substeps: int  #: FDM steps per control period
    #: (5, n) float64 the coming period's wind, rows :data:`fdm_bridge.plant.WIND_FIELDS` (W_k [m/s],
    #: W'_k [m/s^2]); read only when ``params.wind``, then left at the hold's end value (module docstring)
    wind: np.ndarray


class WindSample(NamedTuple):
    """The wind at one follower at one time (paper's frame, x forward, z up)."""

    wx: float  #: [m/s]
    wz: float  #: [m/s]
    wx_rate: float  #: [m/s^2]
    wz_rate: float  #: [m/s^2]
    q_gust: float  #: the rotational gust's pitch rate q_g [rad/s]: the aerodynamics see q - q_g


class Forces(NamedTuple):
    """What the derivatives of one follower's state take from its inputs: the commands clipped, the thrust and
    elevator acting (the lag's and the servo's states when on, else the clipped commands) and the aerodynamic
    forces at them (:func:`fdm_bridge.aero.longitudinal_forces`)."""

    thrust_cmd: float  #: the thrust command clipped to [T_min, T_max] [N]
    elevator_cmd: float  #: the elevator command clipped to +-delta_max [rad]
    thrust: float  #: the thrust acting [N]
    elevator: float  #: the elevator acting [rad]
    lift: float  #: L [N]
    drag: float  #: D [N]
    moment: float  #: M [N m]


@jit_inline
def forces(s: FollowerState, thrust_cmd: float, elevator_cmd: float, P: SimplifiedPlantRecord) -> Forces:
    """The inputs acting on one follower's state ``s`` under held commands thrust_cmd [N], elevator_cmd [rad], and
    the lift, drag and moment they give (the first half of :func:`derivatives`)."""
    af = P.airframe
    elevator_cmd = clip_to_interval(elevator_cmd, -af.elevator_limit_rad, af.elevator_limit_rad)
    thrust_cmd = clip_to_interval(thrust_cmd, af.thrust_min_n, af.thrust_max_n)
    elevator = s.elevator if P.servo else elevator_cmd
    thrust = s.thrust if P.thrust_lag else thrust_cmd
    lift, drag, moment = longitudinal_forces(s.V, s.alpha, s.q, elevator, P.density_kg_m3, af, P.stall)
    return Forces(thrust_cmd, elevator_cmd, thrust, elevator, lift, drag, moment)


@jit_inline
def derivatives_of_forces(s: FollowerState, f: Forces, P: SimplifiedPlantRecord) -> FollowerState:
    """d/dt of one follower's state ``s`` under the inputs and forces ``f`` (:func:`forces` at ``s``): eqs. 2-7
    with the realism options (module docstring; the second half of :func:`derivatives`)."""
    af = P.airframe
    thrust, lift, drag, moment = f.thrust, f.lift, f.drag, f.moment
    V, gamma, alpha = s.V, s.gamma, s.alpha
    m, g = af.mass_kg, P.gravity_mps2
    x_dot = V * math.cos(gamma)  # (2)
    V_dot = (thrust * math.cos(alpha) - drag) / m - g * math.sin(gamma)  # (3)
    z_dot = V * math.sin(gamma)  # (4)
    gamma_dot = (lift - m * g * math.cos(gamma) + thrust * math.sin(alpha)) / (m * V)  # (5)
    alpha_dot = s.q - gamma_dot  # (6)
    q_dot = moment / af.iyy_kg_m2  # (7)
    if P.servo:
        rate = P.servo_rate_limit_rad_s
        elevator_dot = clip_to_interval((f.elevator_cmd - s.elevator) / P.servo_tau_s, -rate, rate)
    else:
        elevator_dot = 0.0
    thrust_dot = (f.thrust_cmd - s.thrust) / P.thrust_tau_s if P.thrust_lag else 0.0
    return FollowerState(x_dot, z_dot, V_dot, gamma_dot, alpha_dot, q_dot, thrust_dot, elevator_dot)


@jit
def derivatives(s: FollowerState, thrust_cmd: float, elevator_cmd: float, P: SimplifiedPlantRecord) -> FollowerState:
    """d/dt of one follower's state ``s`` under held commands thrust_cmd [N], elevator_cmd [rad]
    (eqs. 2-7 with the realism options, module docstring): :func:`derivatives_of_forces` of :func:`forces`."""
    return derivatives_of_forces(s, forces(s, thrust_cmd, elevator_cmd, P), P)


@jit
def derivatives_in_wind(
    s: FollowerState, thrust_cmd: float, elevator_cmd: float, P: SimplifiedPlantRecord, w: WindSample
) -> FollowerState:
    """:func:`derivatives` in the wind ``w``: eqs. (2w), (3w), (4w), (5w), (6) of the module docstring
    (V and gamma air-relative), with the lift and moment of the pitch rate relative to the air, q - q_g."""
    in_air = FollowerState(s.x, s.z, s.V, s.gamma, s.alpha, s.q - w.q_gust, s.thrust, s.elevator)
    d = derivatives(in_air, thrust_cmd, elevator_cmd, P)  # its alpha_dot, of q - q_g, is replaced below
    cos_g, sin_g = math.cos(s.gamma), math.sin(s.gamma)
    gamma_dot = d.gamma + (w.wx_rate * sin_g - w.wz_rate * cos_g) / s.V  # (5w)
    return FollowerState(
        d.x + w.wx,  # (2w)
        d.z + w.wz,  # (4w)
        d.V - (w.wx_rate * cos_g + w.wz_rate * sin_g),  # (3w)
        gamma_dot,
        s.q - gamma_dot,  # (6)
        d.q,
        d.thrust,
        d.elevator,
    )


@jit
def wind_sample(wind: np.ndarray, i: int, tau: float) -> WindSample:
    """Follower i's wind ``tau`` [s] into the period held in ``wind`` (5, n): W_k + W'_k tau, W'_k, q_g."""
    wx, wz = held_wind(wind, i, tau)
    return WindSample(wx, wz, wind[WX_RATE_ROW, i], wind[WZ_RATE_ROW, i], wind[Q_GUST_ROW, i])


@jit
def _plus(s: FollowerState, a: float, k: FollowerState) -> FollowerState:
    """s + a k, field by field."""
    return FollowerState(
        s.x + a * k.x,
        s.z + a * k.z,
        s.V + a * k.V,
        s.gamma + a * k.gamma,
        s.alpha + a * k.alpha,
        s.q + a * k.q,
        s.thrust + a * k.thrust,
        s.elevator + a * k.elevator,
    )


@jit
def _rk4_sum(k1: FollowerState, k2: FollowerState, k3: FollowerState, k4: FollowerState) -> FollowerState:
    """k1 + 2 k2 + 2 k3 + k4, field by field."""
    return FollowerState(
        k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x,
        k1.z + 2.0 * k2.z + 2.0 * k3.z + k4.z,
        k1.V + 2.0 * k2.V + 2.0 * k3.V + k4.V,
        k1.gamma + 2.0 * k2.gamma + 2.0 * k3.gamma + k4.gamma,
        k1.alpha + 2.0 * k2.alpha + 2.0 * k3.alpha + k4.alpha,
        k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q,
        k1.thrust + 2.0 * k2.thrust + 2.0 * k3.thrust + k4.thrust,
        k1.elevator + 2.0 * k2.elevator + 2.0 * k3.elevator + k4.elevator,
    )


@jit
def rk4_step(
    s: FollowerState, thrust_cmd: float, elevator_cmd: float, P: SimplifiedPlantRecord, h: float
) -> FollowerState:
    """One classic RK4 step of h [s] from ``s``, commands held."""
    k1 = derivatives(s, thrust_cmd, elevator_cmd, P)
    k2 = derivatives(_plus(s, 0.5 * h, k1), thrust_cmd, elevator_cmd, P)
    k3 = derivatives(_plus(s, 0.5 * h, k2), thrust_cmd, elevator_cmd, P)
    k4 = derivatives(_plus(s, h, k3), thrust_cmd, elevator_cmd, P)
    return _plus(s, h / 6.0, _rk4_sum(k1, k2, k3, k4))


@jit
def rk4_step_in_wind(
    s: FollowerState,
    thrust_cmd: float,
    elevator_cmd: float,
    P: SimplifiedPlantRecord,
    h: float,
    wind: np.ndarray,
    i: int,
    j: int,
) -> FollowerState:
    """:func:`rk4_step` in follower i's held wind (``wind`` (5, n)) for the period's step j (from j h
    to (j + 1) h into the period): each stage takes the wind at its own time."""
    w_start = wind_sample(wind, i, j * h)
    w_mid = wind_sample(wind, i, (j + 0.5) * h)
    w_end = wind_sample(wind, i, (j + 1) * h)
    k1 = derivatives_in_wind(s, thrust_cmd, elevator_cmd, P, w_start)
    k2 = derivatives_in_wind(_plus(s, 0.5 * h, k1), thrust_cmd, elevator_cmd, P, w_mid)
    k3 = derivatives_in_wind(_plus(s, 0.5 * h, k2), thrust_cmd, elevator_cmd, P, w_mid)
    k4 = derivatives_in_wind(_plus(s, h, k3), thrust_cmd, elevator_cmd, P, w_end)
    return _plus(s, h / 6.0, _rk4_sum(k1, k2, k3, k4))


@jit
def load_follower(y: np.ndarray, i: int) -> FollowerState:
    """Follower i's column of y (8, n)."""
    return FollowerState(
        y[X_ROW, i],
        y[Z_ROW, i],
        y[V_ROW, i],
        y[GAMMA_ROW, i],
        y[ALPHA_ROW, i],
        y[Q_ROW, i],
        y[THRUST_ROW, i],
        y[ELEVATOR_ROW, i],
    )


@jit
def store_follower(y: np.ndarray, i: int, s: FollowerState) -> None:
    """Write ``s`` into follower i's column of y (8, n) (any strides)."""
    y[X_ROW, i] = s.x
    y[Z_ROW, i] = s.z
    y[V_ROW, i] = s.V
    y[GAMMA_ROW, i] = s.gamma
    y[ALPHA_ROW, i] = s.alpha
    y[Q_ROW, i] = s.q
    y[THRUST_ROW, i] = s.thrust
    y[ELEVATOR_ROW, i] = s.elevator


@jit
def integrate_period(
    y: np.ndarray, thrust_cmd: np.ndarray, elevator_cmd: np.ndarray, P: SimplifiedPlantRecord, h: float, substeps: int
) -> None:
    """Advance y (8, n) in place by ``substeps`` RK4 steps of h [s], commands (n,) [N], [rad] held."""
    for i in range(y.shape[1]):
        s = load_follower(y, i)
        for _ in range(substeps):
            s = rk4_step(s, thrust_cmd[i], elevator_cmd[i], P, h)
        store_follower(y, i, s)


@jit
def integrate_period_in_wind(
    y: np.ndarray,
    thrust_cmd: np.ndarray,
    elevator_cmd: np.ndarray,
    P: SimplifiedPlantRecord,
    h: float,
    substeps: int,
    wind: np.ndarray,
) -> None:
    """:func:`integrate_period` in the held wind ``wind`` (5, n) (step j starts j h into the period),
    then the wind rows to the hold's end value W_k + W'_k (substeps h), in place."""
    for i in range(y.shape[1]):
        s = load_follower(y, i)
        for j in range(substeps):
            s = rk4_step_in_wind(s, thrust_cmd[i], elevator_cmd[i], P, h, wind, i, j)
        store_follower(y, i, s)
    hold_wind(wind, substeps * h)


@jit
def read_state(
    y: np.ndarray, thrust_cmd: np.ndarray, elevator_cmd: np.ndarray, P: SimplifiedPlantRecord, out: np.ndarray
) -> None:
    """The plant state of y (8, n) flown under the commands (n,) into ``out`` (8, n) (rows in
    STATE_FIELDS order, any strides): the thrust and elevator acting are the lagged thrust and the
    servo's elevator, or the clipped commands where the lag / the servo is off."""
    af = P.airframe
    for i in range(y.shape[1]):
        s = load_follower(y, i)
        thrust = s.thrust if P.thrust_lag else clip_to_interval(thrust_cmd[i], af.thrust_min_n, af.thrust_max_n)
        elevator = (
            s.elevator if P.servo else clip_to_interval(elevator_cmd[i], -af.elevator_limit_rad, af.elevator_limit_rad)
        )
        store_follower(out, i, FollowerState(s.x, s.z, s.V, s.gamma, s.alpha, s.q, thrust, elevator))


@jit
def advance_period(
    step: SimplifiedStep, thrust_cmd: np.ndarray, elevator_cmd: np.ndarray, bank_cmd: np.ndarray, out: np.ndarray
) -> None:
    """Hold the commands (n,) [N], [rad] for one control period (``step.substeps`` RK4 steps, in place
    in ``step.y``; in the held wind ``step.wind`` when ``step.params.wind``), then write the plant state
    into ``out`` (8, n) as :func:`read_state` does.  ``bank_cmd`` (n,) is not read: the 2-D plant has no
    lateral axes (the generic :func:`fdm_bridge.plant.advance_period`'s signature)."""
    if step.params.wind:
        integrate_period_in_wind(step.y, thrust_cmd, elevator_cmd, step.params, step.h, step.substeps, step.wind)
    else:
        integrate_period(step.y, thrust_cmd, elevator_cmd, step.params, step.h, step.substeps)
    read_state(step.y, thrust_cmd, elevator_cmd, step.params, out)


# The compiled closed loop advances a simplified plant through the generic fdm_bridge.plant.advance_period.
register_compiled_advance(SimplifiedStep, advance_period)
