"""Synchronised path timing: one clock for every follower's progress along its straight path.

The paper's law (23) drives follower i towards its slot p_id at a pace set by its own error, and
its collision-avoidance region Omega_ib (the strip of half-width c_i around the path, Section 2.3)
keeps it apart from the others only while those regions are disjoint, c_i < eps_bar_i / 2.  When
two paths overlap (a lane: a column, a grid or a ring moved forward, where a slot lies on
another's path) eps_bar_i is 0 and no static region exists.  Then the followers are flown
*synchronised*: follower i's target is the point of its path at the common progress s(t),

    r_i(t) = p_id(t) + (1 - s(t)) b_i,        r_dot_i(t) = p_dot_id(t) - s_dot(t) b_i,

with b_i = p_i(0) - p_id (eq. 14) and the smooth profile

    s(t) = (1 - cos(pi t / T)) / 2   for 0 <= t <= T,   s = 1 after,

so s(0) = 0 and s_dot(0) = s_dot(T) = 0: every target starts at its follower and stops at its slot,
together.  The law (23) is unchanged; it is given e_ip = p_i - r_i(t) and p_dot_id = r_dot_i(t).
b_i is perpendicular to the lateral normal b'_i, so l_i and the prescribed-performance envelope
are the same as the paper's.

What it guarantees: with an assignment that minimises the sum of squared path lengths
(:mod:`controller.assignment`, ``capt``), every pair satisfies (p_i - p_j) . (g_i - g_j) >= 0, and the
targets keep ||r_i - r_j|| >= min(start separation, slot separation) / sqrt(2) at every t
(Turpin, Michael and Kumar 2014).  The runner computes the exact minimum over t of each pair's target
distance (:func:`synchronised_clearance`); follower i's region is the disc of radius c_i about r_i(t),
c_i a fraction of that clearance, so the regions stay disjoint at every t.  T comes from the relative-
speed cap and the braking authority (``docs/controller.md``, "Defaults derived from the airframe and the
formation").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from controller.errors import ConfigError
from controller.jit import jit

__all__ = [
    "PathTimingParams",
    "PathTimingRecord",
    "PATH_TIMING_MODES",
    "progress",
    "synchronised_clearance",
    "profile_peaks",
]

PathTimingMode = Literal["auto", "free", "synchronised"]
PATH_TIMING_MODES: tuple[str, ...] = ("auto", "free", "synchronised")


class PathTimingRecord(NamedTuple):
    """The timing as the kernels read it."""

    synchronised: bool
    duration_s: float  #: T [s]


@dataclass(frozen=True)
class PathTimingParams:
    """How the followers' progress along their paths is timed.

    Attributes:
        mode: ``"free"``: each follower closes on its slot under (23) alone (the paper);
            ``"synchronised"``: every target moves along its path on the common clock s(t) (module
            docstring); ``"auto"``: synchronised exactly when the static regions cannot keep the
            paths apart (some eps_bar_i below the collision radius), decided when the scenario is
            resolved.
        duration_s: T [s], the time the targets take from the starts to the slots; None = derived
            from the longest path, the relative-speed cap and the braking authority.
    """

    mode: PathTimingMode = "auto"
    duration_s: float | None = None

    def __post_init__(self) -> None:
        if self.mode not in PATH_TIMING_MODES:
            raise ConfigError(f"mode = {self.mode!r}: must be one of {', '.join(PATH_TIMING_MODES)}")
        if self.duration_s is not None and not (math.isfinite(self.duration_s) and self.duration_s > 0.0):
            raise ConfigError(f"duration_s = {self.duration_s!r}: must be null or a finite number > 0 s")

    def record(self) -> PathTimingRecord:
        """``auto`` or an unset duration must be resolved first (``testbed.plan.derived_defaults``); both fly free
        here."""
        if self.mode == "synchronised" and self.duration_s is not None:
            return PathTimingRecord(True, float(self.duration_s))
        return PathTimingRecord(False, 1.0)


@jit
def progress(t: float, p: PathTimingRecord) -> tuple[float, float]:
    """(s(t), s_dot(t) [1/s]) of the common profile; (1, 0) when the followers fly free or t >= T."""
    if not p.synchronised or t >= p.duration_s:
        return 1.0, 0.0
    if t <= 0.0:
        return 0.0, 0.0
    w = math.pi / p.duration_s
    return 0.5 * (1.0 - math.cos(w * t)), 0.5 * w * math.sin(w * t)


def profile_peaks(duration_s: float) -> tuple[float, float]:
    """(max s_dot [1/s], max |s_ddot| [1/s^2]) of the profile: pi / (2 T) and pi^2 / (2 T^2)."""
    w = math.pi / duration_s
    return 0.5 * w, 0.5 * w * w


def synchronised_clearance(starts: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """min over s in [0, 1] of ||x_i(s) - x_j(s)||, x_i(s) = (1 - s) p_i + s g_i: (n, n) [m], inf on the diagonal.

    The difference of two targets moves on the segment from dp = p_i - p_j to dg = g_i - g_j, so the
    minimum is the distance from the origin to that segment (closed form).

    Args:
        starts: p_i (n, 2) [m]; targets: g_i (n, 2) [m], both in the leader-fixed frame.
    """
    p = np.asarray(starts, dtype=float)
    g = np.asarray(targets, dtype=float)
    dp = p[:, None, :] - p[None, :, :]
    dd = (g[:, None, :] - g[None, :, :]) - dp
    denom = np.einsum("ijk,ijk->ij", dd, dd)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(denom > 0.0, -np.einsum("ijk,ijk->ij", dp, dd) / np.where(denom > 0.0, denom, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    out = np.linalg.norm(dp + s[..., None] * dd, axis=-1)
    np.fill_diagonal(out, np.inf)
    return out
