"""Artificial-potential-field formation law with inter-UAV repulsion: the baseline of Fig. 15.

Potentials (O. Khatib, "Real-time obstacle avoidance for manipulators and mobile robots",
IJRR 5(1), 90-98, 1986: quadratic attraction to the goal, FIRAS repulsion inside an influence
distance rho_0; the multi-agent form takes every other UAV as a moving point obstacle):

    U_att,i = k_att |e_ip|^2 / 2,                              e_ip = p_i - p_id
    U_rep,ij = k_rep (1/d_ij - 1/rho_0)^2 / 2  for d_ij < rho_0, else 0,   d_ij = |p_i - p_j|

and the velocity command is the negative gradient, on top of the slot's own motion:

    u_i = -k_att e_ip + sum_{j != i, d_ij < rho_0} k_rep (1/d_ij - 1/rho_0) (1/d_ij^2) (p_i - p_j)/d_ij
    p_dot_des_i = p_dot_id + u_i,  [V_bar_i, gamma_bar_i] = g_ip^{-1} p_dot_des_i           (18)

Follower i needs only the positions of the UAVs within rho_0 (local sensing, not communication:
the distributed property concerns what a follower *hears*; the APF baseline also *sees*).  The
same ``max_relative_speed`` bound (direction kept) and the same logged Section 3.1 terms as
:mod:`controller.position_law`.
d_ij is floored at ``min_distance`` so that coincident points give a finite command.

Defaults (k_att 0.5 1/s, k_rep 200 m^4/s, rho_0 6 m) are ours, chosen for the paper's two-UAV
example (Section 4, Fig. 15: starts [0, -10], [0, 10], slots [20, -5], [20, 5]):

* good allocation (each to the slot on its own side): the separation stays >= 10 m > rho_0,
  the repulsion never acts, and e_ip(t) = e_ip(0) exp(-k_att t) exactly;
* bad allocation (crossed): the UAVs meet head-on on x = 20 and stop at z = -+h with
  k_att (h + 5) = k_rep (1/(2h) - 1/rho_0) / (4 h^2), h = 1.5467 m: both 6.547 m short of their
  slots.  This is a true equilibrium, and the mirror-symmetric configuration is invariant (a
  fixed-step integration keeps it bit for bit), but it is a saddle of U, not a minimum: along
  the relative along-track coordinate delta = x_1 - x_2 the linearisation is
  delta_dot = (2 F/d - k_att) delta = (5 k_att / h) delta (F = k_att (h + 5), d = 2 h), 1.62 1/s
  here, for every choice of gains (2F/d - k_att = 5 k_att/h > 0).  Any asymmetry (1e-6 m)
  lets the UAVs slide past each other and converge (:func:`head_on_equilibrium`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

from controller.errors import ConfigError
from controller.jit import jit
from controller.position_error import GeometryRecord
from controller.position_law import (
    FollowerKinematics,
    PositionCommand,
    check_law_options,
    command_from_relative_velocity,
    speed_bound,
    terms_at,
)
from controller.prescribed_performance import PerformanceBoundRecord

__all__ = [
    "ApfParams",
    "ApfRecord",
    "repulsion",
    "apf_relative_velocity",
    "apf_position_command",
    "head_on_equilibrium",
]


class ApfRecord(NamedTuple):
    k_att: float
    k_rep: float
    rho_0: float
    min_distance: float
    max_relative_speed: float  #: +inf = unbounded
    envelope_ratio_limit: float


@dataclass(frozen=True)
class ApfParams:
    """Gains of the APF law (module docstring for the defaults).

    Attributes:
        k_att: attraction gain [1/s].
        k_rep: repulsion gain [m^4/s] (the eta of Khatib's FIRAS potential in velocity units).
        rho_0: influence distance [m].
        min_distance: floor on d_ij [m] (coincident points).
        max_relative_speed: bound [m/s] on ||u_i||, direction kept; None = unbounded.
        envelope_ratio_limit: clip of |l_i| / (c_i varpi_i) before the logged eps_i, rho_i.
    """

    k_att: float = 0.5
    k_rep: float = 200.0
    rho_0: float = 6.0
    min_distance: float = 1e-3
    max_relative_speed: float | None = None
    envelope_ratio_limit: float = 1.0 - 1e-6

    def __post_init__(self) -> None:
        values = {"k_att": self.k_att, "k_rep": self.k_rep, "rho_0": self.rho_0, "min_distance": self.min_distance}
        if not all(np.isfinite(v) and v > 0.0 for v in values.values()):
            raise ConfigError(f"APF parameters must be finite and > 0, got {values}")
        if self.min_distance >= self.rho_0:
            raise ConfigError(f"min_distance {self.min_distance} must be < rho_0 {self.rho_0}")
        check_law_options(None, None, self.max_relative_speed, self.envelope_ratio_limit)

    def record(self) -> ApfRecord:
        return ApfRecord(
            float(self.k_att),
            float(self.k_rep),
            float(self.rho_0),
            float(self.min_distance),
            speed_bound(self.max_relative_speed),
            float(self.envelope_ratio_limit),
        )


@jit
def repulsion(i: int, x: np.ndarray, z: np.ndarray, p: ApfRecord) -> tuple[float, float]:
    """sum_j k_rep (1/d - 1/rho_0) (1/d^2) (p_i - p_j)/d over the UAVs j != i with d_ij < rho_0 [m/s].

    Args:
        i: the follower.
        x, z: sensed positions of all UAVs, (n,) each [m] (inertial or LFRF: only differences enter).
    """
    r_x = 0.0
    r_z = 0.0
    for j in range(x.shape[0]):
        if j == i:
            continue
        dx = x[i] - x[j]
        dz = z[i] - z[j]
        d = math.sqrt(dx * dx + dz * dz)
        if d < p.rho_0:
            d_used = max(d, p.min_distance)
            magnitude = p.k_rep * (1.0 / d_used - 1.0 / p.rho_0) / (d_used * d_used)
            r_x += magnitude / d_used * dx
            r_z += magnitude / d_used * dz
    return r_x, r_z


@jit
def apf_relative_velocity(
    i: int, x: np.ndarray, z: np.ndarray, e_x: float, e_z: float, p: ApfRecord
) -> tuple[float, float]:
    """u_i = -k_att e_ip + repulsion [m/s] (before any bound); x, z as in :func:`repulsion`."""
    r_x, r_z = repulsion(i, x, z, p)
    return -p.k_att * e_x + r_x, -p.k_att * e_z + r_z


@jit
def apf_position_command(
    i: int,
    x: np.ndarray,
    z: np.ndarray,
    kin: FollowerKinematics,
    t: float,
    geometry: GeometryRecord,
    performance: PerformanceBoundRecord,
    p: ApfRecord,
) -> PositionCommand:
    """The APF law for follower i, sensing the positions x, z (n,) [m] of all UAVs (the Section 3.1
    terms for the log only)."""
    terms, varpi, varpi_dot = terms_at(i, kin, t, geometry, performance, p.envelope_ratio_limit)
    u_raw_x, u_raw_z = apf_relative_velocity(i, x, z, kin.e_x, kin.e_z, p)
    return command_from_relative_velocity(terms, u_raw_x, u_raw_z, p.max_relative_speed, kin, varpi, varpi_dot)


def head_on_equilibrium(half_gap: float, params: ApfParams = ApfParams()) -> tuple[float, float]:
    """(h, rate) of the crossed two-UAV deadlock (module docstring).

    Two UAVs on one vertical line, slots at z = +-``half_gap`` each on the other's side: they
    stop at z = -+h with k_att (h + half_gap) = k_rep (1/(2h) - 1/rho_0)/(4h^2), 0 < 2h < rho_0.
    ``rate`` = 2 F/(2h) - k_att = k_att half_gap / h [1/s] is the growth rate of an along-track
    offset between them (> 0: a saddle).
    """
    if half_gap <= 0.0:
        raise ConfigError(f"half_gap must be > 0, got {half_gap}")

    def balance(h: float) -> float:
        return params.k_att * (h + half_gap) - params.k_rep * (1.0 / (2.0 * h) - 1.0 / params.rho_0) / (4.0 * h * h)

    h = brentq(balance, 1e-9 * params.rho_0, 0.5 * params.rho_0, xtol=1e-14)
    return h, params.k_att * half_gap / h
