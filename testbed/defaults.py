"""The formation's plan and the defaults derived from the airframe and the formation (issue 11).

:func:`plan_formation` fixes what Section 2.3 fixes at t = 0 (the assignment, eps_bar_i, c_i) and, for
synchronised timing (:mod:`controller.path_timing`), the targets' clearances.  :func:`derive_controller`
turns the scenario's controller into the one that flies, when ``controller.derived_bounds`` is true:

1. **Relative-speed cap from the braking and acceleration authority.**  Closing on its slot at relative
   speed v, the position law asks for an along-track deceleration of about k11 v (k11: the law's linear
   gain).  Zero thrust gives a_brake = D/m + g sin(gamma), full thrust a_acc = (T_max - D)/m - g sin(gamma),
   each at the leader's airspeed and flight-path angle, taken at their worst over the flight.  The cap is
   lowered to ``AUTHORITY_MARGIN * min(a_brake, a_acc) / k11``.  At the paper's condition (30 m/s, level)
   a_brake = 1.02 m/s^2 and the rule gives 3.07 m/s, above the default 3 m/s: Table 1 is unchanged.  A
   descent at 2 m/s (a_brake = 0.40 m/s^2) gets 1.2 m/s.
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
4. **PPC floor from the leader's manoeuvre.**  The followers lag a manoeuvring leader; the floor of the
   envelope c_i varpi_inf must hold that lag.  varpi_inf is raised to ``LAG_S2 * a_bar / min_i c_i`` (a_bar the
   bound of the leader's acceleration) when that is larger, at most ``VARPI_INF_MAX``.

Each rule is in docs/controller.md with its evidence.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from controller.assignment import assign, avoidance_radius, min_segment_distance
from controller.nominal_model import NominalAirframe
from controller.path_timing import synchronised_clearance

__all__ = [
    "Formation",
    "plan_formation",
    "start_margin",
    "initial_relative_velocity",
    "Authority",
    "authority",
    "derive_controller",
    "resolve_derived",
    "AUTHORITY_MARGIN",
    "ENVELOPE_E_FOLDINGS",
    "LAG_S2",
    "VARPI_INF_MAX",
    "LEADER_SAMPLES",
]

AUTHORITY_MARGIN = 0.9
"""Fraction of the airframe's braking / acceleration authority the position law may ask for."""
ENVELOPE_E_FOLDINGS = 3.0
"""varpi(t) is at its floor (within 5 % of the way from varpi_0) after this many 1 / kappa."""
LAG_S2 = 0.4
"""c_i varpi_inf >= LAG_S2 * a_bar [m]: twice the lateral lag per unit leader acceleration measured on both
plants (docs/controller.md) [s^2]."""
VARPI_INF_MAX = 0.4
"""varpi_inf is never raised above this (it must stay below varpi_0 = 0.5)."""
LEADER_SAMPLES = 1001
"""Samples of the leader's path over the flight for its worst flight condition."""


@dataclass(frozen=True)
class Formation:
    """What Algorithm 1 and Section 2.3 fix at t = 0, in the leader-fixed frame."""

    starts: np.ndarray  #: p_bar_i(0) moved back along its path by :func:`start_margin` (free timing), (n, 2) [m]
    slot_numbers: np.ndarray  #: 1-based slot of each follower, (n,)
    slot_offsets: np.ndarray  #: p_bar_id, (n, 2) [m]
    eps_bar: np.ndarray  #: smallest distance from segment i to any other, (n,) [m]
    c: np.ndarray  #: collision-avoidance radius c_i, (n,) [m]
    sync_clearance: np.ndarray  #: smallest distance of target i to any other under synchronised timing, (n,) [m]
    synchronised: bool  #: the followers fly on the common clock of controller/path_timing.py

    @property
    def b(self) -> np.ndarray:
        return self.starts - self.slot_offsets


def _needs_synchronised(scenario, eps_bar: np.ndarray, sync_clearance: np.ndarray) -> bool:
    mode = scenario.controller.path_timing.mode
    if mode != "auto":
        return mode == "synchronised"
    if scenario.controller.position_law != "paper" or len(eps_bar) < 2:
        return False
    worst = float(np.min(eps_bar))
    return worst < scenario.collision_radius_m and float(np.min(sync_clearance)) > worst


def plan_formation(scenario) -> Formation:
    """The assignment (``scenario.assignment``), eps_bar_i, the timing and the radii c_i.

    c_i = ``avoidance_fraction`` times eps_bar_i (free timing, the paper) or times the synchronised
    clearance (synchronised timing: the discs of radius c_i about the targets stay disjoint).
    """
    leader0 = scenario.leader.position(0.0)
    starts = np.array([f.position_m for f in scenario.followers], dtype=float) - leader0
    slots = np.array([f.slot_m for f in scenario.followers], dtype=float)
    slot = assign(starts, slots, method=scenario.assignment, lane_width=scenario.collision_radius_m)
    offsets = slots[slot]
    sync = synchronised_clearance(starts, offsets).min(axis=1)
    synchronised = _needs_synchronised(scenario, min_segment_distance(starts, offsets), sync)
    if not synchronised:
        starts = starts + start_margin(scenario, starts, offsets)[:, None] * _unit(starts - offsets)
    eps_bar = min_segment_distance(starts, offsets)
    basis = sync if synchronised else eps_bar
    if scenario.controller.position_law != "paper" and np.any(basis <= 0.0):
        # A baseline law flown on crossing segments (e.g. the APF's bad allocation): no region of
        # the paper exists; c_i only sizes the logged envelope and region (half the collision radius).
        basis = np.where(basis > 0.0, basis, scenario.collision_radius_m)
    c = avoidance_radius(basis, scenario.avoidance_fraction, c_max=None if np.all(np.isfinite(basis)) else 1.0)
    return Formation(starts, slot + 1, offsets, eps_bar, c, sync, synchronised)


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    return v / np.where(norm > 0.0, norm, 1.0)


def initial_relative_velocity(scenario) -> np.ndarray:
    """p_dot_i(0) - p_dot_l(0), (n, 2) [m/s]: each start velocity V (cos gamma, sin gamma) less the leader's."""
    v_l = np.asarray(scenario.leader.velocity(0.0), dtype=float)
    gamma = np.array([f.gamma_rad for f in scenario.followers], dtype=float)
    speed = np.array([f.airspeed_mps for f in scenario.followers], dtype=float)
    return np.column_stack([speed * np.cos(gamma), speed * np.sin(gamma)]) - v_l


def start_margin(scenario, starts: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """How far [m] each follower drifts back along its path before its speed loop arrests it, (n,).

    A start sits on the rear arc of its region Omega_ib (radius ||b_i|| about the slot), so a follower that
    starts slower than the leader along its path leaves the region at once.  Its backward relative speed
    v_b = max(0, -u_i . (p_dot_i(0) - p_dot_l(0))), u_i the unit vector start -> slot, decays through the
    speed loop's first-order response exp(-k21 t), a drift of v_b / k21.  The path's start (b_i, eq. 14) is
    moved back by that much, on the same line, so the region holds the drift; it is 0 for a follower that
    starts at the leader's velocity (Table 1).  Free timing only: synchronised targets are discs.
    """
    u = _unit(targets - starts)
    backward = np.maximum(0.0, -np.einsum("ij,ij->i", u, initial_relative_velocity(scenario)))
    return backward / scenario.controller.velocity.k21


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


def authority(scenario, nominal: NominalAirframe, thrust_max_n: float) -> Authority:
    """:class:`Authority` along the scenario's leader path over [0, duration]."""
    t = np.linspace(0.0, scenario.duration_s, LEADER_SAMPLES)
    v = scenario.leader.velocity(t)
    speed = np.hypot(v[:, 0], v[:, 1])
    gamma = np.arctan2(v[:, 1], v[:, 0])
    drag = drag_per_mass(nominal, speed, gamma)
    g_sin = nominal.gravity_mps2 * np.sin(gamma)
    brake = drag + g_sin
    accel = thrust_max_n / nominal.mass_kg - drag - g_sin
    kb, ka = int(np.argmin(brake)), int(np.argmin(accel))
    return Authority(
        float(brake[kb]), float(accel[ka]), (float(speed[kb]), float(gamma[kb])), (float(speed[ka]), float(gamma[ka]))
    )


def _active_law(params):
    """(name of the law's params field, its linear gain's field name) of the active position law."""
    return {"paper": ("position", "k11"), "backstepping": ("backstepping", "k1"), "apf": ("apf", "k_att")}[
        params.position_law
    ]


def transit_time(length_m: np.ndarray, cap: float, gain: float, threshold_m: float) -> float:
    """Longest free transit [s]: at the cap down to d* = cap / gain, then exp(-gain t) to ``threshold_m``."""
    d_star = cap / gain
    L = np.asarray(length_m, dtype=float)
    cruise = np.maximum(L - d_star, 0.0) / cap
    tail = np.log(np.maximum(np.minimum(L, d_star), threshold_m) / threshold_m) / gain
    return float(np.max(cruise + tail))


def derive_controller(scenario, nominal: NominalAirframe, thrust_max_n: float, formation: Formation):
    """The scenario's :class:`~controller.formation_controller.ControllerParams` with the derived bounds
    (module docstring) and the timing resolved; unchanged but for the timing when ``derived_bounds`` is false."""
    params = scenario.controller
    timing = params.path_timing
    mode = "synchronised" if formation.synchronised else "free"
    length = np.linalg.norm(formation.b, axis=1)
    law_field, gain_field = _active_law(params)
    law = getattr(params, law_field)
    gain = float(getattr(law, gain_field))
    cap = math.inf if law.max_relative_speed is None else float(law.max_relative_speed)
    perf = params.performance
    auth = authority(scenario, nominal, thrust_max_n)
    usable = AUTHORITY_MARGIN * min(auth.brake_mps2, auth.accel_mps2)
    if params.derived_bounds and gain > 0.0 and usable > 0.0:
        cap = min(cap, usable / gain)
        law = dataclasses.replace(law, max_relative_speed=cap)
    duration = timing.duration_s
    if mode == "synchronised" and duration is None:
        b_max = float(length.max())
        duration = max(
            math.pi * b_max / (2.0 * cap), math.pi * math.sqrt(b_max / (2.0 * usable)) if usable > 0 else 0.0
        )
    if params.derived_bounds and gain > 0.0 and math.isfinite(cap):
        transit = (
            duration if mode == "synchronised" else transit_time(length, cap, gain, scenario.convergence_threshold_m)
        )
        kappa = min(perf.kappa, ENVELOPE_E_FOLDINGS / transit) if transit and transit > 0 else perf.kappa
        lag = LAG_S2 * scenario.leader.acceleration_bound_mps2
        varpi_inf = perf.varpi_inf
        c_min = float(np.min(formation.c))
        if c_min > 0.0:
            varpi_inf = max(varpi_inf, min(VARPI_INF_MAX, lag / c_min))
        perf = dataclasses.replace(perf, kappa=kappa, varpi_inf=varpi_inf)
    timing = dataclasses.replace(
        timing, mode=mode, duration_s=duration if mode == "synchronised" else timing.duration_s
    )
    return dataclasses.replace(params, **{law_field: law}, performance=perf, path_timing=timing)


def resolve_derived(scenario):
    """``scenario`` with its controller from :func:`derive_controller` (the nominal airframe at the scenario's
    origin altitude, the thrust limit of the scenario and the airframe).  Idempotent."""
    from fdm_bridge import environment_at, load_airframe
    from testbed.nominal import nominal_airframe

    airframe = load_airframe()
    nominal = nominal_airframe(airframe, environment_at(scenario.origin_altitude_m))
    thrust_max = min(scenario.limits.thrust_max_n, airframe.thrust_max_n)
    controller = derive_controller(scenario, nominal, thrust_max, plan_formation(scenario))
    return dataclasses.replace(scenario, controller=controller)
