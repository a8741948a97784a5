"""The formation as Section 2.3 fixes it at t = 0: the assignment, the paths, eps_bar_i and c_i, and whether the
followers fly free or on the common clock of synchronised timing (:mod:`controller.path_timing`).

:func:`plan_formation` runs once per flight, inside :func:`testbed.plan.flight_plan.plan_flight`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.assignment import assign, avoidance_radius, min_segment_distance
from controller.law_registry import position_law
from controller.path_timing import synchronised_clearance
from fdm_bridge.options import RealismOptions

__all__ = [
    "Formation",
    "plan_formation",
    "initial_relative_velocity",
    "start_drift",
    "start_margin",
    "C_WITHIN_B",
    "MIN_PATH_M",
]

C_WITHIN_B = 0.9
"""c_i is at most this fraction of ||b_i||: eq. (20) needs 0 < c_i < ||b_i|| (a start near its slot)."""
MIN_PATH_M = 0.1
"""Shortest path p_i(0) -> p_id [m] eq. (20) admits with c_i = C_WITHIN_B ||b_i||: sigma_i < 1 needs
||b_i|| > about 0.055 m (tanh b + 0.9 tanh 0.9 b > 0.1); a shorter path is refused before the flight."""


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
    if not position_law(scenario.controller.position_law).paper_regions or len(eps_bar) < 2:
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
    if not position_law(scenario.controller.position_law).paper_regions and np.any(basis <= 0.0):
        # A baseline law flown on crossing segments (e.g. the APF's bad allocation): no region of
        # the paper exists; c_i only sizes the logged envelope and region (half the collision radius).
        basis = np.where(basis > 0.0, basis, scenario.collision_radius_m)
    c = avoidance_radius(basis, scenario.avoidance_fraction, c_max=None if np.all(np.isfinite(basis)) else 1.0)
    c = np.minimum(c, C_WITHIN_B * np.linalg.norm(starts - offsets, axis=1))  # eq. (20) needs c_i < ||b_i||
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


def start_drift(scenario, starts: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """How far each follower drifts across its path before the inner loops arrest its start velocity.

    Returns (drift [m], velocity across the path [m/s], rate [1/s]), the first two (n,): the velocity across
    the path p_i(0) -> p_id relative to the leader, over the slower inner loop's rate min(k21, k31) (a
    first-order response).  Flown, the position law's pull towards the path makes the drift smaller, about
    0.4 of this on mixed starts; a start much faster than the leader drifts further, since shedding its
    excess speed takes Delta V / a_brake rather than 1 / k21 (``random_heavy_7``: 4 m flown against 2.1 m
    estimated for 2.8 m/s excess at 22 m/s)."""
    d = np.asarray(targets, dtype=float) - np.asarray(starts, dtype=float)
    length = np.linalg.norm(d, axis=1)
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / np.where(length > 0.0, length, 1.0)[:, None]
    across = np.abs(np.einsum("ij,ij->i", normal, initial_relative_velocity(scenario)))
    rate = min(scenario.controller.velocity.k21, scenario.controller.flight_path.k31)
    return across / rate, across, float(rate)


def start_margin(scenario, starts: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """How far [m] each follower drifts back along its path before it can follow the leader, (n,).

    A start sits on the rear arc of its region Omega_ib (radius ||b_i|| about the slot), so a follower that
    falls back along its path at t = 0 leaves the region at once.  Two causes, added:

    * it starts slower than the leader along its path: the backward relative speed
      v_b = max(0, -u_i . (p_dot_i(0) - p_dot_l(0))), u_i the unit vector start -> slot, decays through the
      speed loop's first-order response exp(-k21 t), a drift of v_b / k21;
    * the leader accelerates away along the path at t = 0 (a_f = max(0, u_i . p_ddot_l(0))) while the
      follower's thrust is still at its trim: no thrust can act before the engine's lag tau_T
      (``RealismOptions.thrust_tau_s``, 0.1 s, the slower of the two plants), a drift of a_f tau_T^2 / 2,
      counted twice (flown on JSBSim: 1.0 mm for a_f = 0.45 m/s^2, against 4.5 mm here).

    The path's start (b_i, eq. 14) is moved back by that much, on the same line, so the region holds the drift.
    Free timing only: synchronised targets are discs.  On Table 1 (the leader's 0.02 m/s^2 is vertical, so a_f
    is at most 0.003 m/s^2 along the paths) the margin is below 0.03 mm.
    """
    u = _unit(targets - starts)
    backward = np.maximum(0.0, -np.einsum("ij,ij->i", u, initial_relative_velocity(scenario)))
    ahead = np.maximum(0.0, u @ np.asarray(scenario.leader.acceleration(0.0), dtype=float))
    tau = RealismOptions().thrust_tau_s
    return backward / scenario.controller.velocity.k21 + ahead * tau * tau
