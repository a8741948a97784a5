"""The defaults derived from the airframe and the formation.

:func:`derive_controller` turns the scenario's controller into the one that flies, when
``controller.derived_bounds`` is true:

1. **Relative-speed cap from the braking and acceleration authority.**  Closing on its slot at relative
   speed v, the position law asks for an along-track deceleration of about k11 v (k11: the law's linear
   gain).  Zero thrust gives a_brake = D/m + g sin(gamma), full thrust a_acc = (T_max - D)/m - g sin(gamma),
   each at the leader's airspeed and flight-path angle, taken at their worst over the flight.  The cap is
   lowered to ``AUTHORITY_MARGIN * min(a_brake, a_acc) / k11``.  At the paper's condition (30 m/s, level)
   a_brake = 1.02 m/s^2 and the rule gives 3.07 m/s, above the default 3 m/s: Table 1 is unchanged.  A
   steady descent at 2 m/s (a_brake = 0.40 m/s^2) gets 1.2 m/s; with the paper's sine on top (at worst
   2.1 m/s down) 1.10 m/s.
2. **Timing.**  ``path_timing.mode = auto`` flies the paper's law synchronised (:mod:`controller.path_timing`)
   when the static regions cannot keep the paths apart: some eps_bar_i below the collision radius while the
   synchronised targets keep more clearance than the static paths.  The baselines (backstepping, APF) always
   fly free, as published.  T is the shortest that keeps the targets' peak speed B_max pi / (2 T) within the
   cap and their peak acceleration B_max pi^2 / (2 T^2) within ``AUTHORITY_MARGIN * min(a_brake, a_acc)``.
3. **PPC decay from the transit time.**  kappa is lowered to ``ENVELOPE_E_FOLDINGS / T_transit``, so that the
   envelope reaches its floor only once the slowest follower has arrived.  Free flight: the cap holds the
   relative speed until the law's linear part takes over at d* = cap / k11, then the error decays as
   exp(-k11 t) down to the convergence threshold: T_transit = (B_max - d*) / cap + ln(d* / threshold) / k11.
   Synchronised: T_transit = T.  Table 1: 14.2 s, kappa <= 0.21 1/s, above the default 0.2.
4. **PPC floor from the leader's manoeuvre and the graph.**  The followers lag a manoeuvring leader, and
   each follower's slot p_id rests on its estimate of the leader, which is only as good as the observer's
   error through the graph (:func:`observer_error`, the observer stepped along the leader's path, so the
   graph's depth enters as what it costs).  The floor of the envelope c_i varpi_inf must hold both:
   varpi_inf is raised to ``max_i (LAG_S2 * a_bar + OBSERVER_MARGIN * e_i) / c_i`` (a_bar the bound of the
   leader's acceleration, e_i follower i's largest observer error) when that is larger, at most
   ``VARPI_INF_MAX``.
5. **PPC start from the start's drift.**  A follower whose start velocity crosses its path drifts across it
   before the inner loops arrest it (:func:`start_drift`, a first-order estimate); varpi_0 is raised to
   ``max_i drift_i / c_i`` when that is larger, at most ``VARPI_0_MAX``, so that the envelope at t = 0 holds
   the drift inside the region.
6. **Speed commands about the leader's speed.**  ``speed_command_limits`` is widened to cover the leader's
   airspeed -/+ ``SPEED_BAND_MPS`` over the flight, inside the envelope less ``ENVELOPE_SPEED_MARGIN``
   (:func:`speed_command_band`); the paper's 22-38 m/s is that band about 30 m/s, so Table 1 is unchanged.
7. **Elevator system faster at speed.**  The inner loops were tuned at 30 m/s.  Faster, the airframe's pitch
   response outruns the lag of the elevator system (35) (1 / k38) in series with the servo (0.05 s, 6 rad/s
   on JSBSim), and the pitch loop limit-cycles into stall: with k38 = 20 the diamond diverged from 36 m/s.
   k38 is raised to k38 (V_max / 30 m/s)^3 (:func:`elevator_bandwidth`); the cube follows the measured boundary
   (stable up to about 35, 41 and 44 m/s with k38 = 20, 30 and 40: the diamond and a V of five flown on JSBSim at
   30-45 m/s with each k38, and 0.05 rad steps of :func:`testbed.studies.inner_loop_step.inner_loop_step`).

Each rule is in docs/controller.md with its evidence.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from controller.flight_path_loop import FlightPathLoopParams
from controller.law_registry import position_law
from controller.nominal_model import NominalAirframe
from controller.observer import observer_tracking_error
from testbed.plan.formation import Formation, start_drift

__all__ = [
    "Authority",
    "authority",
    "derive_controller",
    "AUTHORITY_MARGIN",
    "ELEVATOR_TUNED_SPEED_MPS",
    "ELEVATOR_SPEED_EXPONENT",
    "elevator_bandwidth",
    "ENVELOPE_E_FOLDINGS",
    "LAG_S2",
    "OBSERVER_MARGIN",
    "observer_error",
    "envelope_floor_needed",
    "ActiveLaw",
    "active_law",
    "transit_times",
    "VARPI_INF_MAX",
    "VARPI_0_MAX",
    "LEADER_SAMPLES",
    "SPEED_BAND_MPS",
    "ENVELOPE_SPEED_MARGIN",
    "leader_path",
    "speed_command_band",
]

ELEVATOR_TUNED_SPEED_MPS = 30.0
"""The airspeed the inner loops were tuned at (the paper's condition, docs/controller.md "Gains") [m/s]."""
ELEVATOR_SPEED_EXPONENT = 3.0
"""k38 grows as (V / ELEVATOR_TUNED_SPEED_MPS)^3 above it (rule 7; the measured stability boundary)."""
AUTHORITY_MARGIN = 0.9
"""Fraction of the airframe's braking / acceleration authority the position law may ask for."""
ENVELOPE_E_FOLDINGS = 3.0
"""varpi(t) is at its floor (within 5 % of the way from varpi_0) after this many 1 / kappa."""
LAG_S2 = 0.4
"""c_i varpi_inf >= LAG_S2 * a_bar [m]: twice the lateral lag per unit leader acceleration measured on both
plants (docs/controller.md) [s^2]."""
OBSERVER_MARGIN = 2.0
"""c_i varpi_inf >= OBSERVER_MARGIN * e_i: the floor holds twice follower i's largest observer error (the
same factor of two as LAG_S2)."""
VARPI_0_MAX = 0.9
"""varpi_0 is never raised above this (the envelope at t = 0 stays inside the region, varpi <= 1)."""
VARPI_INF_MAX = 0.4
"""varpi_inf is never raised above this (it must stay below varpi_0 = 0.5)."""
LEADER_SAMPLES = 1001
"""Least number of samples of the leader's path over the flight (:func:`leader_path`)."""
SPEED_BAND_MPS = 8.0
"""The speed commands reach this far below and above the leader's airspeed [m/s] (Table 1's 22-38 m/s about
30 m/s)."""
ENVELOPE_SPEED_MARGIN = 0.2
"""Speed commands stay this fraction of the envelope's lowest airspeed inside the envelope (1.2 V_min, V_min
being about the stall speed: 15.6 m/s at alpha_max = 0.4 rad for the Aerosonde at 300 m)."""


@dataclass(frozen=True)
class Authority:
    """What the airframe gives along its flight path over the leader's path, at its worst.

    Attributes:
        brake_mps2: min over the flight of D/m + g sin(gamma) at zero thrust [m/s^2].
        accel_mps2: min over the flight of (T_max - D)/m - g sin(gamma) at full thrust [m/s^2].
        brake_at: (airspeed [m/s], gamma [rad]) where braking is weakest.
        accel_at: (airspeed [m/s], gamma [rad]) where acceleration is weakest.
    """

    brake_mps2: float
    accel_mps2: float
    brake_at: tuple[float, float]
    accel_at: tuple[float, float]


def drag_per_mass(nominal: NominalAirframe, airspeed, gamma):
    """D/m [m/s^2] in steady flight: D = 0.5 rho V^2 S (CD_p + k CL^2), CL = m g cos(gamma) / (0.5 rho V^2 S)."""
    qs = 0.5 * nominal.density_kg_m3 * np.asarray(airspeed, dtype=float) ** 2 * nominal.wing_area_m2
    cl = nominal.mass_kg * nominal.gravity_mps2 * np.cos(gamma) / qs
    return qs * (nominal.CD_p + nominal.k_induced * cl**2) / nominal.mass_kg


def leader_path(scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The leader's path sampled over [0, duration]: (t [s], airspeed [m/s], flight-path angle [rad]), each (K,).

    At least ``LEADER_SAMPLES`` samples and 64 per period of the leader's sine (at most 200,001)."""
    w = scenario.leader.sine_omega_rad_s
    samples = LEADER_SAMPLES
    if w > 0.0:
        samples = max(samples, int(math.ceil(scenario.duration_s * w / (2 * math.pi) * 64)) + 1)
    t = np.linspace(0.0, scenario.duration_s, min(samples, 200_001))
    v = scenario.leader.velocity(t)
    return t, np.hypot(v[:, 0], v[:, 1]), np.arctan2(v[:, 1], v[:, 0])


def speed_command_band(scenario) -> tuple[float, float]:
    """The speed command limits V_bar in [lo, hi] [m/s] that fly (rule 5).

    With ``derived_bounds``: ``controller.speed_command_limits`` widened to the leader's slowest and fastest
    airspeed -/+ ``SPEED_BAND_MPS`` (rounded to whole m/s, so that a leader's small sine does not move the edges),
    inside [(1 + ENVELOPE_SPEED_MARGIN) V_min, V_max - ENVELOPE_SPEED_MARGIN V_min] (V_min, V_max: ``envelope``
    airspeeds).  Without: ``controller.speed_command_limits`` as given."""
    lo, hi = (float(x) for x in scenario.controller.speed_command_limits)
    if not scenario.controller.derived_bounds:
        return lo, hi
    _, speed, _ = leader_path(scenario)
    env = scenario.envelope
    floor = (1.0 + ENVELOPE_SPEED_MARGIN) * env.airspeed_min_mps
    ceiling = env.airspeed_max_mps - ENVELOPE_SPEED_MARGIN * env.airspeed_min_mps
    lo = min(lo, max(floor, float(round(speed.min() - SPEED_BAND_MPS))))
    hi = max(hi, min(ceiling, float(round(speed.max() + SPEED_BAND_MPS))))
    return lo, hi


def elevator_bandwidth(scenario) -> float:
    """k38 of the elevator system (35) that flies [1/s] (rule 7): the scenario's, raised to
    k38_0 (V_max / ELEVATOR_TUNED_SPEED_MPS)^ELEVATOR_SPEED_EXPONENT when ``derived_bounds`` (k38_0 the default
    k38 the loops were tuned with, V_max the leader's fastest airspeed rounded to 0.1 m/s).  Idempotent."""
    k38 = float(scenario.controller.flight_path.elevator.k38)
    if not scenario.controller.derived_bounds:
        return k38
    _, speed, _ = leader_path(scenario)
    ratio = round(float(speed.max()), 1) / ELEVATOR_TUNED_SPEED_MPS
    tuned = FlightPathLoopParams().elevator.k38
    return max(k38, tuned * ratio**ELEVATOR_SPEED_EXPONENT) if ratio > 1.0 else k38


def authority(scenario, nominal: NominalAirframe, thrust_max_n: float) -> Authority:
    """:class:`Authority` along the scenario's leader path over [0, duration] (:func:`leader_path`)."""
    _, speed, gamma = leader_path(scenario)
    drag = drag_per_mass(nominal, speed, gamma)
    g_sin = nominal.gravity_mps2 * np.sin(gamma)
    brake = drag + g_sin
    accel = thrust_max_n / nominal.mass_kg - drag - g_sin
    kb, ka = int(np.argmin(brake)), int(np.argmin(accel))
    return Authority(
        float(brake[kb]), float(accel[ka]), (float(speed[kb]), float(gamma[kb])), (float(speed[ka]), float(gamma[ka]))
    )


@dataclass(frozen=True)
class ActiveLaw:
    """The position law that flies and its linear gain."""

    field: str  #: its parameters' field in ControllerParams: ``position``, ``backstepping`` or ``apf``
    gain_field: str  #: its linear gain's field: ``k11``, ``k1`` or ``k_att``
    gain: float  #: that gain [1/s]
    cap: float  #: its relative-speed cap [m/s], inf when unbounded

    @property
    def gain_name(self) -> str:
        """The gain's scenario field below ``controller`` (``position.k11``)."""
        return f"{self.field}.{self.gain_field}"


def active_law(params) -> ActiveLaw | None:
    """The active position law of ``params`` (a ControllerParams), or None for a per-tick law (its gains are its
    own: nothing is derived from them)."""
    spec = position_law(params.position_law)
    if spec.params_field is None or spec.gain_field is None:
        return None
    field, gain_field = spec.params_field, spec.gain_field
    law = getattr(params, field)
    cap = math.inf if law.max_relative_speed is None else float(law.max_relative_speed)
    return ActiveLaw(field, gain_field, float(getattr(law, gain_field)), cap)


def transit_times(params, length_m: np.ndarray, threshold_m: float) -> np.ndarray | None:
    """Each follower's transit time [s], (n,), for rule 3; None when the active law has no positive gain.

    Synchronised (``path_timing`` resolved): T for every follower.  Free: at the cap down to d* = cap / k,
    then exp(-k t) down to ``threshold_m`` (``length_m``: ||b_i|| [m], (n,))."""
    L = np.asarray(length_m, dtype=float)
    if params.path_timing.mode == "synchronised" and params.path_timing.duration_s is not None:
        return np.full(L.shape, float(params.path_timing.duration_s))
    law = active_law(params)
    if law is None or law.gain <= 0.0:
        return None
    d_star = law.cap / law.gain
    cruise = np.maximum(L - d_star, 0.0) / law.cap
    tail = np.log(np.maximum(np.minimum(L, d_star), threshold_m) / threshold_m) / law.gain
    return cruise + tail


def observer_error(scenario) -> np.ndarray:
    """Largest error of each follower's leader-position estimate over the flight [m], (n,): the scenario's
    observer and graph stepped at the control rate along the leader's path, from the leader's state at
    t = 0 (:func:`controller.observer.observer_tracking_error`; no plant is flown).  Cached on what it
    depends on (a resolve of a 256-follower, 600 s scenario would otherwise step it for 1.6 s each time)."""
    key = (scenario.leader, scenario.effective_graph(), scenario.n, scenario.controller.observer)
    return _observer_error(*key, scenario.rates, float(scenario.duration_s)).copy()


@functools.lru_cache(maxsize=64)
def _observer_error(leader, graph_spec, n, observer, rates, duration_s) -> np.ndarray:
    dt = 1.0 / rates.to_plant_rates().control_rate_hz
    t = np.arange(int(round(duration_s / dt)) + 1) * dt
    broadcast = np.ascontiguousarray(np.stack([leader.position(t), leader.velocity(t)], axis=1))
    graph = graph_spec.to_graph(n)
    return np.asarray(observer_tracking_error(broadcast, dt, graph.record(), observer.record()))


def envelope_floor_needed(scenario, c: np.ndarray, obs_error: np.ndarray) -> np.ndarray:
    """The least varpi_inf per follower that holds the manoeuvre lag and the observer error (rule 4), (n,)."""
    lag = LAG_S2 * scenario.leader.acceleration_bound_mps2
    need = lag + OBSERVER_MARGIN * np.asarray(obs_error, dtype=float)
    return np.where(c > 0.0, need / np.where(c > 0.0, c, 1.0), math.inf)


def derive_controller(scenario, nominal: NominalAirframe, thrust_max_n: float, formation: Formation):
    """The scenario's :class:`~controller.formation_controller.ControllerParams` with the derived bounds
    (module docstring) and the timing resolved; unchanged but for the timing when ``derived_bounds`` is false."""
    params = scenario.controller
    timing = params.path_timing
    mode = "synchronised" if formation.synchronised else "free"
    length = np.linalg.norm(formation.b, axis=1)
    active = active_law(params)
    law = None if active is None else getattr(params, active.field)
    gain, cap = (0.0, math.inf) if active is None else (active.gain, active.cap)
    perf = params.performance
    auth = authority(scenario, nominal, thrust_max_n)
    usable = AUTHORITY_MARGIN * min(auth.brake_mps2, auth.accel_mps2)
    if params.derived_bounds and gain > 0.0 and usable > 0.0 and law is not None:
        cap = min(cap, usable / gain)
        law = dataclasses.replace(law, max_relative_speed=cap)
    duration = timing.duration_s
    if mode == "synchronised" and duration is None:
        b_max = float(length.max())
        duration = max(
            math.pi * b_max / (2.0 * cap), math.pi * math.sqrt(b_max / (2.0 * usable)) if usable > 0 else 0.0
        )
    timing = dataclasses.replace(
        timing, mode=mode, duration_s=duration if mode == "synchronised" else timing.duration_s
    )
    elevator = dataclasses.replace(params.flight_path.elevator, k38=elevator_bandwidth(scenario))
    laws = {} if active is None else {active.field: law}
    flown = dataclasses.replace(
        params,
        **laws,
        path_timing=timing,
        speed_command_limits=speed_command_band(scenario),
        flight_path=dataclasses.replace(params.flight_path, elevator=elevator),
    )
    if params.derived_bounds and gain > 0.0 and math.isfinite(cap):
        times = transit_times(flown, length, scenario.convergence_threshold_m)
        transit = 0.0 if times is None else float(np.max(times))
        kappa = min(perf.kappa, ENVELOPE_E_FOLDINGS / transit) if transit > 0 else perf.kappa
        need = float(np.max(envelope_floor_needed(scenario, formation.c, observer_error(scenario))))
        varpi_inf = perf.varpi_inf
        if math.isfinite(need):
            varpi_inf = max(varpi_inf, min(VARPI_INF_MAX, need))
        drift, _, _ = start_drift(scenario, formation.starts, formation.slot_offsets)
        c = formation.c
        start_need = float(np.max(np.where(c > 0.0, drift / np.where(c > 0.0, c, 1.0), 0.0)))
        varpi_0 = max(perf.varpi_0, min(VARPI_0_MAX, start_need))
        perf = dataclasses.replace(perf, kappa=kappa, varpi_inf=varpi_inf, varpi_0=varpi_0)
    return dataclasses.replace(flown, performance=perf)
