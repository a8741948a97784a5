"""Plain backstepping position law: the comparison of Fig. 14 (no collision avoidance).

Eq. (23) with the collision-avoidance parts removed: no prescribed-performance term (eps_i) and
no position-error term S_ie; the virtual control uses e_ip = p_i - p_id alone,

    p_dot_des_i = p_dot_id + u_i,   u_i = -k1 e_ip - k2 sig^r(e_ip)
    [V_bar_i, gamma_bar_i] = g_ip^{-1} p_dot_des_i,   g_ip = diag(cos gamma_i, V_i)         (18)

i.e. the standard finite-time backstepping step for p_dot = g_ip p_i2 with V = |e_ip|^2 / 2
(V_dot = -k1 |e|^2 - k2 e^T sig^r(e) under exact tracking; Lemma 1 with r < 1).  The options
are those of :mod:`controller.position_law`: ``sig_mode`` ("elementwise" as printed or "norm",
e ||e||^(r-1)), ``max_relative_speed`` (the norm of u_i bounded, direction kept), 0 < r < 1.
With ``sig_mode="norm"`` the closed loop of a kinematic point (p_dot = p_dot_des) moves each
follower on the straight line to its slot with ||e|| obeying d||e||/dt = -k1 ||e|| - k2 ||e||^r,
solved by ||e(t)||^(1-r) = (||e0||^(1-r) + k2/k1) exp(-(1-r) k1 t) - k2/k1 (finite time).

Only u_i differs between the position laws: the formation controller bounds it, adds p_dot_id
and applies g_ip^{-1} the same way for all three, and logs the geometric terms of Section 3.1
(:func:`controller.position_law.section_terms`) for every law -- this one does not use them;
``lyapunov`` is then the paper's V_i1 (22) on the same state, for comparison with the full law.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from controller.errors import ConfigError
from controller.jit import jit
from controller.position_error import GeometryRecord
from controller.position_law import (
    FollowerKinematics,
    PositionCommand,
    SigMode,
    check_law_options,
    command_from_relative_velocity,
    sig_vector,
    speed_bound,
    terms_at,
)
from controller.prescribed_performance import PerformanceBoundRecord

__all__ = [
    "BacksteppingParams",
    "BacksteppingRecord",
    "backstepping_relative_velocity",
    "backstepping_position_command",
]


class BacksteppingRecord(NamedTuple):
    k1: float
    k2: float
    r: float
    sig_norm: bool
    max_relative_speed: float  #: +inf = unbounded
    envelope_ratio_limit: float


@dataclass(frozen=True)
class BacksteppingParams:
    """Gains of the plain backstepping law; defaults are the paper's printed k_i11, k_i12.

    Attributes:
        k1: linear gain [1/s]; 5 (k_i11 of Section 4, the gain of the same term in eq. 23).
        k2: finite-time gain [m^(1-r)/s]; 0.8 (k_i12).
        r: 0 < r < 1 (Lemma 1); 7/9 as in :class:`~controller.position_law.PositionLawParams`.
        sig_mode: "elementwise" (as printed) or "norm".
        max_relative_speed: bound [m/s] on ||u_i||, direction kept; None = unbounded.
        envelope_ratio_limit: clip of |l_i| / (c_i varpi_i) before the logged eps_i, rho_i.
    """

    k1: float = 5.0
    k2: float = 0.8
    r: float = 7.0 / 9.0
    sig_mode: SigMode = "elementwise"
    max_relative_speed: float | None = None
    envelope_ratio_limit: float = 1.0 - 1e-6

    def __post_init__(self) -> None:
        gains = {"k1": self.k1, "k2": self.k2}
        if not all(np.isfinite(k) and k >= 0.0 for k in gains.values()):
            raise ConfigError(f"backstepping gains must be finite and >= 0, got {gains}")
        check_law_options(self.r, self.sig_mode, self.max_relative_speed, self.envelope_ratio_limit)

    def record(self) -> BacksteppingRecord:
        return BacksteppingRecord(
            float(self.k1),
            float(self.k2),
            float(self.r),
            self.sig_mode == "norm",
            speed_bound(self.max_relative_speed),
            float(self.envelope_ratio_limit),
        )


@jit
def backstepping_relative_velocity(e_x: float, e_z: float, p: BacksteppingRecord) -> tuple[float, float]:
    """u_i = -k1 e_ip - k2 sig^r(e_ip) [m/s] for e_ip = p_i - p_id [m] (before any bound)."""
    s_x, s_z = sig_vector(e_x, e_z, p.r, p.sig_norm)
    return -p.k1 * e_x - p.k2 * s_x, -p.k1 * e_z - p.k2 * s_z


@jit
def backstepping_position_command(
    i: int,
    kin: FollowerKinematics,
    t: float,
    geometry: GeometryRecord,
    performance: PerformanceBoundRecord,
    p: BacksteppingRecord,
) -> PositionCommand:
    """The plain backstepping law for follower i (the Section 3.1 terms for the log only)."""
    terms, varpi, varpi_dot = terms_at(i, kin, t, geometry, performance, p.envelope_ratio_limit)
    u_raw_x, u_raw_z = backstepping_relative_velocity(kin.e_x, kin.e_z, p)
    return command_from_relative_velocity(terms, u_raw_x, u_raw_z, p.max_relative_speed, kin, varpi, varpi_dot)
