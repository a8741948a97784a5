"""Formation reconstruction: which follower flies to which formation slot.

Paper, Section 2.3.  Everything here works in the leader-fixed reference frame (LFRF): origin at the virtual leader,
axes parallel to the inertial ones, column 0 = x (forward, m), column 1 = z (up, m).

Symbols (paper -> code)
-----------------------
``p̄_i(0)``           ``initial_positions[i]``: start of follower i in the LFRF, shape (n, 2), m.
``p̄_jp = d_jl``      ``slot_offsets[j]``: formation slot j relative to the leader, shape (n, 2), m.
``p̄_id``             ``slot_offsets[slot[i]]``: the slot assigned to follower i (the output of :func:`assign`).
``b̄_i``              ``p̄_id - p̄_i(0)``: the straight segment follower i is kept near.
``ε_ij``              :func:`segment_distances`: distance between segments i and j (inf on the diagonal).
``ε̄_i``               :func:`min_segment_distance`: ``min_{j != i} ε_ij``.
``c_i``               :func:`avoidance_radius`: radius of the arc A_iB_i, ``0 < c_i < ε̄_i / 2``.

Algorithm 1 (``method="ray_scan"``), as implemented
---------------------------------------------------
Angles are measured clockwise from the negative x axis in the usual picture (x right, z up): a direction
``(dx, dz)`` has angle ``atan2(dz, -dx) mod 2π``, so -x -> 0, +z -> π/2, +x -> π, -z -> 3π/2.

1. Sort the followers by z ascending (stable, ties keep the input order); the sorted rank is the paper's index S_i.
2. Take the remaining follower with the smallest S_i as the pivot; the ray starts in the -x direction (angle 0).
3. Rotate the ray clockwise about the pivot.  The first remaining point it meets (the smallest clockwise angle from
   the ray's current direction, among remaining slots and remaining other followers) decides:

   * a slot j: follower ``pivot`` gets slot j, both leave the sets (paper eq. 12), and the scan restarts at step 2
     ("Return 2");
   * another follower ĩ: ĩ becomes the pivot and the ray keeps its current direction (the direction from the old
     pivot to ĩ) and goes on rotating about ĩ ("Return 3", rotating-ray reading).

   Several followers met at once (collinear with the pivot on the ray; Assumption 3 allows three collinear
   followers) are passed through: the ray pivots on the farthest of them.  A slot met together with another point
   is an Assumption 3 violation and raises :class:`AssumptionError`.
4. Stop when every follower has a slot.

"Return 3" read literally (restart at -x about the new pivot) can hop between two followers forever although
Assumptions 2 and 3 hold, e.g. followers (0, 0), (-1, 10) and slots (0.5, -20), (0.6, -21): see
``docs/paper-notes.md``.  The rotating ray is used instead.  Within one round (between two matches) the state is
the pair (old pivot, new pivot), which fixes the ray direction, and the sets do not change, so the walk is a
deterministic map on a finite state set; a repeated state means an endless loop, and :func:`assign` raises
:class:`AssumptionError` on it instead of looping.  With Assumptions 2 and 3 no loop was found in about 2e5 random
configurations (n = 2..300); with the slots inside the starts' hull (Assumption 2 broken) the ray can walk round the
hull forever, which is what the guard catches (see the tests).

Cost: a hop is a few vector operations over the remaining points, O(n).  A round restarts at the same lowest
follower and repeats the previous round's walk up to the pivot that was matched (removing points that were not the
first hit does not change the first hit), so the walk is kept on a stack and resumed instead of repeated, and the
angle rows are cached per pivot (``formation bench`` times the scan at n = 100 and 1000, docs/performance.md).

The paper claims that the segments ``p̄_i(0) -> p̄_id`` never cross under Assumptions 2 and 3; the tests check this
on random configurations rather than trusting it.  ``method="hungarian"`` (minimum total Euclidean length, scipy's
``linear_sum_assignment``) is offered as an alternative; a minimum-length assignment in the plane never has two
properly crossing segments (swapping the targets of a crossing pair would shorten it, by the triangle inequality).

``method="capt"`` minimises the sum of *squared* path lengths (Turpin, Michael and Kumar, "CAPT: Concurrent
assignment and planning of trajectories for multiple robots", IJRR 33(1), 2014).  Its optimality against swapping
the targets of any pair i, j reads ``(p_i - p_j) . (g_i - g_j) >= 0``: no pair reverses its order along the line
between them, which in a lane (starts and slots nearly on one line, where every assignment has the same total
Euclidean length and ``hungarian`` is a tie) keeps the front start on the front slot.  What it guarantees: if the
followers moved synchronised along their straight paths, x_i(t) = (1 - s) p_i + s g_i with one s(t) for all, then
|x_i - x_j|^2 = (1 - s)^2 |dp|^2 + s^2 |dg|^2 + 2 s (1 - s) dp . dg >= ((1 - s)^2 + s^2) min(|dp|, |dg|)^2, so every
pair stays at least min(start separation, slot separation) / sqrt(2) apart (a test samples it).  Under synchronised
path timing (:mod:`controller.path_timing`, which ``path_timing: auto`` chooses for lanes) the followers' targets move
exactly so, r_i(t) = (1 - s(t)) p_i(0) + s(t) p_id in the LFRF, so the bound holds for the targets and for the
followers as closely as they track them; under free timing (the paper's) each follower closes on its slot under its
own law, and the bound is the geometry's promise, not the flight's.  It needs no Assumption 2 or 3.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from controller.errors import AssumptionError, ConfigError

__all__ = [
    "ASSIGNMENT_METHODS",
    "DEFAULT_COLLINEAR_TOL",
    "assign",
    "avoidance_radius",
    "check_assumptions",
    "min_segment_distance",
    "segment_distance",
    "segment_distances",
    "segments_cross",
]

ASSIGNMENT_METHODS: Final[tuple[str, ...]] = ("ray_scan", "ray_scan_published", "hungarian", "capt", "index")


DEFAULT_COLLINEAR_TOL: Final[float] = 1e-12
"""Default relative tolerance of :func:`check_assumptions` (dimensionless).

Three points are taken as collinear (Assumption 3) when the third point ``c`` lies within ``tol`` of the line
through ``a`` and ``b`` in the sense ``|(b - a) x (c - a)| <= tol * |b - a| * max(|c - a|, |c - b|)``, i.e. when the
sine of the angle between the line and ``c``, seen from whichever of ``a``, ``b`` sees it under the smaller angle,
is at most ``tol``.  Two points coincide, and the Assumption 2 gap is too small, when the distance is at most
``tol * L`` with ``L`` the larger side of the bounding box of all 2n points.
"""

_SCAN_ANGLE_TOL: Final[float] = 1e-13
"""Points whose pseudo-angles (:func:`_pseudo_angle`; 1e-13 is 1e-13 to 2e-13 rad) seen from the pivot are closer
than this are met by the ray at the same time.  This is below the angle ``asin(DEFAULT_COLLINEAR_TOL)`` that
:func:`check_assumptions` guarantees between a slot and a follower seen from another follower, so on accepted
inputs a tie with a slot can only come from two slots that look aligned from far away; it raises, with a message."""

_ROW_CACHE_FLOATS: Final[int] = 2**25  # ray scan: at most this many cached angles (256 MiB)
_MAX_NAMED: Final[int] = 6  # at most this many offending items are listed in one error message


# ----------------------------------------------------------------------------------------------------------------
# input checks
# ----------------------------------------------------------------------------------------------------------------


def _as_points(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """``value`` as a finite float (n, 2) array with n >= 1, else :class:`ConfigError`."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{name} must be a numeric (n, 2) array of LFRF positions in m: {exc}") from exc
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
        raise ConfigError(f"{name} must have shape (n, 2) with n >= 1 (columns x, z in m), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = sorted({int(i) + 1 for i in np.argwhere(~np.isfinite(arr))[:, 0]})
        raise ConfigError(f"{name} has non-finite entries in rows {bad} (1-based)")
    return arr


def _as_pair(
    first: ArrayLike, second: ArrayLike, names: tuple[str, str] = ("initial_positions", "slot_offsets")
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    a = _as_points(first, names[0])
    b = _as_points(second, names[1])
    if a.shape != b.shape:
        raise ConfigError(
            f"{names[0]} and {names[1]} must have the same shape (one per follower), got {a.shape} and {b.shape}"
        )
    return a, b


def _as_point(value: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} must be a finite point (x, z) of shape (2,), got {arr!r}")
    return arr


def _fmt(p: NDArray[np.float64]) -> str:
    return f"({p[0]:.6g}, {p[1]:.6g})"


def _uav(i: int, starts: NDArray[np.float64]) -> str:
    return f"UAV {i + 1} {_fmt(starts[i])}"


def _slot(j: int, slots: NDArray[np.float64]) -> str:
    return f"slot {j + 1} {_fmt(slots[j])}"


# ----------------------------------------------------------------------------------------------------------------
# assumptions 2 and 3
# ----------------------------------------------------------------------------------------------------------------


def check_assumptions(
    initial_positions: ArrayLike, slot_offsets: ArrayLike, tol: float = DEFAULT_COLLINEAR_TOL
) -> None:
    """Raise :class:`AssumptionError` unless the paper's Assumptions 2 and 3 hold.

    Parameters
    ----------
    initial_positions:
        ``p̄_i(0)``, shape (n, 2), LFRF (x forward, z up), m.
    slot_offsets:
        ``p̄_jp = d_jl``, shape (n, 2), LFRF, m.
    tol:
        Relative tolerance, dimensionless, ``0 <= tol < 1`` (see :data:`DEFAULT_COLLINEAR_TOL` for its meaning).

    Checks, in this order (the message names the 1-based UAV and slot numbers with their coordinates):

    1. no two starts and no two slots coincide (distance <= ``tol * L``);
    2. Assumption 2: ``max x`` over the starts < ``min x`` over the slots by more than ``tol * L``.  The max/min x
       of a finite point set equals that of its convex hull, and a vertical line between the hulls separates them,
       so they do not overlap either;
    3. Assumption 3: no slot on a line through two starts, no start on a line through two slots (within ``tol``).
       Three collinear starts (or slots) are allowed, as in the paper.

    Cost: O(n^2 log n) time, O(n * block) memory.

    Raises
    ------
    ConfigError
        Bad shapes, non-finite values or a bad ``tol``.
    AssumptionError
        One of the checks above fails.
    """
    starts, slots = _as_pair(initial_positions, slot_offsets)
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and 0.0 <= tol < 1.0):
        raise ConfigError(f"tol must be a float in [0, 1), got {tol!r}")
    n = starts.shape[0]
    everything = np.vstack([starts, slots])
    scale = float(np.max(np.ptp(everything, axis=0)))
    _check_distinct(starts, lambda i: _uav(i, starts), tol * scale)
    _check_distinct(slots, lambda j: _slot(j, slots), tol * scale)

    # Assumption 2
    gap = float(slots[:, 0].min() - starts[:, 0].max())
    if gap <= tol * scale:
        limit = tol * scale
        bad_uavs = np.flatnonzero(starts[:, 0] >= slots[:, 0].min() - limit)
        bad_slots = np.flatnonzero(slots[:, 0] <= starts[:, 0].max() + limit)
        raise AssumptionError(
            "Assumption 2 fails: every start must lie behind every slot (max x of the starts < min x of the "
            f"slots), but max x of starts = {starts[:, 0].max():.6g} m and min x of slots = "
            f"{slots[:, 0].min():.6g} m. Starts not behind all slots: "
            + ", ".join(_uav(int(i), starts) for i in bad_uavs[:_MAX_NAMED])
            + ("" if bad_uavs.size <= _MAX_NAMED else f" and {bad_uavs.size - _MAX_NAMED} more")
            + "; slots not ahead of all starts: "
            + ", ".join(_slot(int(j), slots) for j in bad_slots[:_MAX_NAMED])
            + ("" if bad_slots.size <= _MAX_NAMED else f" and {bad_slots.size - _MAX_NAMED} more")
        )

    if n < 2:
        return
    hit = _find_collinear(line_points=starts, others=slots, tol=tol)
    if hit is not None:
        a, b, c, s = hit
        raise AssumptionError(
            f"Assumption 3 fails: {_slot(c, slots)} lies on the line through {_uav(a, starts)} and "
            f"{_uav(b, starts)} (sine of the off-line angle {s:.3g} <= tol {tol:.3g})"
        )
    hit = _find_collinear(line_points=slots, others=starts, tol=tol)
    if hit is not None:
        a, b, c, s = hit
        raise AssumptionError(
            f"Assumption 3 fails: {_uav(c, starts)} lies on the line through {_slot(a, slots)} and "
            f"{_slot(b, slots)} (sine of the off-line angle {s:.3g} <= tol {tol:.3g})"
        )


def _check_distinct(points: NDArray[np.float64], name: Callable[[int], str], limit: float) -> None:
    """Raise if two rows of ``points`` are within ``limit`` (m) of each other.  O(n log n) via a sort on x."""
    n = points.shape[0]
    if n < 2:
        return
    order = np.argsort(points[:, 0], kind="stable")
    xs = points[order, 0]
    # compare each point with the following ones whose x is within limit (usually only a few)
    for k in range(1, n):
        close = xs[k:] - xs[:-k] <= limit
        if not close.any():
            break
        idx = np.flatnonzero(close)
        d = np.hypot(*(points[order[idx + k]] - points[order[idx]]).T)
        bad = np.flatnonzero(d <= limit)
        if bad.size:
            i, j = sorted((int(order[idx[bad[0]]]), int(order[idx[bad[0]] + k])))
            raise AssumptionError(
                f"{name(i)} and {name(j)} coincide (distance {d[bad[0]]:.3g} m <= {limit:.3g} m): Assumptions 2 "
                "and 3 need distinct starts and distinct slots"
            )


def _line_angle(dx: NDArray[np.float64], dz: NDArray[np.float64]) -> NDArray[np.float64]:
    """Direction of the line through the origin and (dx, dz), as a monotone "diamond" angle mod π in [-1, 1].

    -1 and 1 are the same (horizontal) line; the slope against the true angle mod π is between 1/2 and 1 per rad,
    so a gap of δ rad between two lines is a gap between δ/2 and δ here.  (0, 0) gives NaN.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(np.copysign(1.0, dz) * -dx / (np.abs(dx) + np.abs(dz)))


def _find_collinear(
    line_points: NDArray[np.float64], others: NDArray[np.float64], tol: float, block: int = 16
) -> tuple[int, int, int, float] | None:
    """A witness (a, b, c, sine) with ``others[c]`` on the line through ``line_points[a]``, ``line_points[b]``.

    For each vertex a, the lines to the other line points and to all ``others`` are ordered by their angle mod π.
    If some c is within an angle δ of some line ab, every gap between neighbours on the arc between them is at
    most δ, and one of those neighbour pairs is a (line point, other) pair.  So: a vertex whose sorted angles have
    no gap below ``asin(tol)`` is clean (fast path: a sort, no argsort); for the others, the (line point, other)
    neighbour pairs are tested with the exact ``|sin| = |u x v| / (|u| |v|)``.  That is the sine of the angle at a;
    visiting every vertex a covers the angle at b too, so this is the measure of :data:`DEFAULT_COLLINEAR_TOL`.
    O(n^2 log n).  Returns None when there is none.
    """
    n = line_points.shape[0]
    m = others.shape[0]
    size = n + m - 1  # lines through a vertex (the vertex itself gives NaN, which sorts last)
    cloud = np.vstack([line_points, others])
    is_other = np.arange(n + m) >= n
    nxt = np.roll(np.arange(size), -1)  # cyclic neighbour (the last pairs with the first)
    gap_limit = math.asin(tol) + 1e-15  # in diamond units a true gap δ is <= δ; 1e-15 covers rounding
    for lo in range(0, n, block):
        rows = np.arange(lo, min(n, lo + block))
        dx = cloud[None, :, 0] - line_points[rows, None, 0]  # (r, n + m): directions from vertex a
        dz = cloud[None, :, 1] - line_points[rows, None, 1]
        ang = _line_angle(dx, dz)
        srt = np.sort(ang, axis=1)[:, :size]
        close = (np.diff(srt, axis=1) <= gap_limit).any(axis=1) | (srt[:, 0] + 2.0 - srt[:, -1] <= gap_limit)
        for row in np.flatnonzero(close):
            order = np.argsort(ang[row])[:size]
            ux, uz = dx[row, order], dz[row, order]
            vx, vz = ux[nxt], uz[nxt]
            sine = np.abs(ux * vz - uz * vx) / np.sqrt((ux * ux + uz * uz) * (vx * vx + vz * vz))
            sine[is_other[order] == is_other[order[nxt]]] = np.inf  # only (line point, other) pairs
            k = int(np.argmin(sine))
            if sine[k] <= tol:
                p, q = int(order[k]), int(order[nxt[k]])
                b, c = (p, q - n) if q >= n else (q, p - n)
                return int(rows[row]), b, c, float(sine[k])
    return None


# ----------------------------------------------------------------------------------------------------------------
# assignment
# ----------------------------------------------------------------------------------------------------------------


def assign(
    initial_positions: ArrayLike,
    slot_offsets: ArrayLike,
    method: str = "ray_scan",
    *,
    tol: float = DEFAULT_COLLINEAR_TOL,
    lane_width: float = 0.0,
) -> NDArray[np.intp]:
    """Assign one formation slot to each follower.

    Parameters
    ----------
    initial_positions:
        ``p̄_i(0)``, shape (n, 2), LFRF (x forward, z up), m.  For the paper's Table 1 this is ``p_i(0) - p_l(0)``.
    slot_offsets:
        ``d_jl``, shape (n, 2), LFRF, m.
    method:
        ``"ray_scan"``: the paper's Algorithm 1 (rotating-ray reading, see the module docstring) with its ties
        made safe: where Assumptions 2 or 3 fail (collinear or interleaved points, where the scan is undefined),
        and where the scan's paths pass closer than ``lane_width`` (nearly collinear points: a lane, in which
        the scan sends a row's front start to its rear slot), the ties are broken by the squared-length order
        of ``"capt"``, which keeps every pair's order.  Elsewhere the result is the scan's.
        ``"ray_scan_published"``: Algorithm 1 as published: checks Assumptions 2 and 3 first with
        :func:`check_assumptions` and refuses when they fail.
        ``"hungarian"``: minimum total Euclidean length ``sum_i |p̄_i(0) - d_slot[i]|``
        (``scipy.optimize.linear_sum_assignment``); no assumption is required.
        ``"capt"``: minimum total *squared* length (module docstring: no pair swaps its order; under
        synchronised motion every pair keeps min(start, slot separation) / sqrt(2)); no assumption is required.
        ``"index"``: follower i takes slot i (the paper's "without Algorithm 1" case).
    tol:
        Passed to :func:`check_assumptions` (``ray_scan`` and ``ray_scan_published``).
    lane_width:
        ``ray_scan``: paths closer than this (m) make a lane (the runner passes the collision radius); 0 = no check.

    Returns
    -------
    slot:
        Integer array, shape (n,), a permutation of ``0..n-1``: follower i flies to ``slot_offsets[slot[i]]``.

    Raises
    ------
    ConfigError
        Unknown ``method``, bad shapes or non-finite values.
    AssumptionError
        ``ray_scan_published``: Assumption 2 or 3 fails, or the scan would not end (a repeated state);
        ``ray_scan``: two starts or two slots coincide, or the scan would not end.
    """
    if not isinstance(method, str) or method not in ASSIGNMENT_METHODS:
        raise ConfigError(f"unknown assignment method {method!r}; allowed: {', '.join(ASSIGNMENT_METHODS)}")
    starts, slots = _as_pair(initial_positions, slot_offsets)
    n = starts.shape[0]
    if method == "index":
        return np.arange(n, dtype=np.intp)
    if method in ("hungarian", "capt"):
        return _linear_sum(starts, slots, "euclidean" if method == "hungarian" else "sqeuclidean")
    if method == "ray_scan_published":
        check_assumptions(starts, slots, tol=tol)
        return _ray_scan(starts, slots)
    scale = float(np.max(np.ptp(np.vstack([starts, slots]), axis=0)))
    _check_distinct(starts, lambda i: _uav(i, starts), tol * scale)
    _check_distinct(slots, lambda j: _slot(j, slots), tol * scale)
    try:
        check_assumptions(starts, slots, tol=tol)
    except AssumptionError:  # the scan's ties are undefined: broken by the squared-length order (capt)
        return _linear_sum(starts, slots, "sqeuclidean")
    slot = _ray_scan(starts, slots)
    if lane_width > 0.0 and n > 1 and float(min_segment_distance(starts, slots[slot]).min()) < lane_width:
        return _linear_sum(starts, slots, "sqeuclidean")  # the scan built a lane: its near-tie broken as above
    return slot


def _linear_sum(starts: NDArray[np.float64], slots: NDArray[np.float64], metric: str) -> NDArray[np.intp]:
    """The assignment minimising the sum of ``metric`` distances (scipy's ``linear_sum_assignment``)."""
    rows, cols = linear_sum_assignment(cdist(starts, slots, metric))
    out = np.empty(starts.shape[0], dtype=np.intp)
    out[rows] = cols
    return out


def _pseudo_angle(dx: NDArray[np.float64], dz: NDArray[np.float64]) -> NDArray[np.float64]:
    """Clockwise angle from -x as a cheap monotone "diamond" angle in [0, 4] (0 -> -x, 1 -> +z, 2 -> +x, 3 -> -z).

    It is an increasing function of ``atan2(dz, -dx) mod 2π`` with slope between 1/2 and 1 per rad (``1 / (1 +
    |sin 2φ|)``), exact to rounding and cheaper than ``np.arctan2``.  The opposite direction is exactly
    2 further on.  A zero direction gives NaN.
    """
    u = -dx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = u / (np.abs(u) + np.abs(dz))
    return np.asarray(np.where(dz >= 0.0, 1.0 - t, 3.0 + t), dtype=float)


def _ray_scan(starts: NDArray[np.float64], slots: NDArray[np.float64]) -> NDArray[np.intp]:
    """Algorithm 1 with the rotating ray; inputs already checked.  See the module docstring.

    Implementation notes (the result is that of the plain restart-at-step-2 procedure):

    * Global point id g < n is follower g, g >= n is slot g - n.  Angles are pseudo-angles (:func:`_pseudo_angle`,
      period 4).  A follower's row of angles to all points is computed when it first becomes a pivot and kept
      until it is matched; removed points get an infinite penalty; the arrays are compacted whenever half of their
      points have been removed.  A hop is a few vector operations over the remaining points.
    * The walk of one round is kept as a stack of (pivot, ray direction).  Removing points that were not the
      first hit does not change the first hit, so after a match at the top pivot the next round, which starts at
      the same lowest follower (unless it was the one matched), repeats the same walk up to the pivot below the
      top: the scan resumes there instead of restarting from the bottom.  The set of states on the stack is the
      set of states of the current round, which is what the loop guard needs.
    """
    n = starts.shape[0]
    result = np.full(n, -1, dtype=np.intp)
    order = np.argsort(starts[:, 1], kind="stable")  # order[k] = follower with S_i = k + 1
    gid = np.arange(2 * n)  # compact position -> global point id
    pts = np.vstack([starts, slots])
    pos = np.arange(2 * n)  # global point id -> compact position (valid for remaining points)
    penalty = np.zeros(2 * n)  # 0 for remaining points, inf for removed ones
    buf = np.empty(2 * n)
    rows: dict[int, NDArray[np.float64]] = {}  # global follower id -> angles to the compact points
    stack: list[tuple[int, float]] = []  # (global pivot id, ray direction) of the current round's walk
    on_stack: set[tuple[int, int]] = set()  # state = (previous pivot or -1, pivot)
    n_left = 2 * n
    next_rank = 0
    while n_left:
        if 2 * n_left <= gid.size and gid.size > 64:
            keep = penalty == 0.0
            gid, pts = gid[keep], pts[keep]
            pos[gid] = np.arange(gid.size)
            penalty, buf = np.zeros(gid.size), np.empty(gid.size)
            rows.clear()
        if not stack:  # a new round: step 2, lowest remaining follower, ray along -x
            while result[order[next_rank]] >= 0:
                next_rank += 1
            stack.append((int(order[next_rank]), 0.0))
            on_stack.add((-1, int(order[next_rank])))
        g_pivot, theta = stack[-1]
        pivot = int(pos[g_pivot])
        row = rows.get(g_pivot)
        if row is None:
            if len(rows) * gid.size > _ROW_CACHE_FLOATS:
                rows.clear()
            row = _pseudo_angle(pts[:, 0] - pts[pivot, 0], pts[:, 1] - pts[pivot, 1])
            rows[g_pivot] = row
        # clockwise angle from the ray, in [0, 4); the origin is moved back by the tie tolerance so that a point on
        # the ray itself (possibly rounded to just below 4) counts as met now
        np.subtract(row, theta - _SCAN_ANGLE_TOL, out=buf)
        np.add(buf, 4.0, out=buf, where=buf < 0.0)  # (cheaper than np.mod)
        buf += penalty
        buf[pivot] = np.inf
        k = int(np.argmin(buf))
        dmin = float(buf[k])
        if np.count_nonzero(buf <= dmin + _SCAN_ANGLE_TOL) > 1:
            tied = np.flatnonzero(buf <= dmin + _SCAN_ANGLE_TOL)
            if (gid[tied] >= n).any():
                names = ", ".join(_slot(int(g) - n, slots) if g >= n else _uav(int(g), starts) for g in gid[tied])
                raise AssumptionError(
                    f"Assumption 3 fails: seen from {_uav(g_pivot, starts)} the points {names} lie on one ray "
                    "(nearly collinear), so Algorithm 1's first hit is undefined"
                )
            dist = np.hypot(*(pts[tied] - pts[pivot]).T)
            k = int(tied[np.argmax(dist)])  # collinear followers: the ray passes on to the farthest
        g_hit = int(gid[k])
        if g_hit >= n:  # a slot: match, remove both, go back to the previous pivot ("Return 2", resumed)
            result[g_pivot] = g_hit - n
            penalty[pivot] = penalty[k] = np.inf
            rows.pop(g_pivot, None)
            n_left -= 2
            stack.pop()
            on_stack.discard((stack[-1][0] if stack else -1, g_pivot))
            continue
        state = (g_pivot, g_hit)
        if state in on_stack:
            raise AssumptionError(
                "Algorithm 1 (rotating ray) does not end: the ray came back to the same pivot and direction "
                "without meeting a slot; last pivots (UAV numbers) "
                + " -> ".join(str(p + 1) for p, _ in stack[-2 * _MAX_NAMED :])
                + f" -> {g_hit + 1}; {n_left // 2} followers remained"
            )
        on_stack.add(state)
        stack.append((g_hit, float(row[k])))  # "Return 3": keep the ray's direction about the new pivot
    return result


# ----------------------------------------------------------------------------------------------------------------
# segment geometry: eps_ij, eps_bar_i, c_i
# ----------------------------------------------------------------------------------------------------------------


def _cross(o: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """z component of (a - o) x (b - o); broadcasts over leading axes; > 0 when o, a, b turn counterclockwise."""
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def _on_box(o: NDArray[np.float64], a: NDArray[np.float64], p: NDArray[np.float64]) -> NDArray[np.bool_]:
    """p inside the axis-aligned box of segment o-a (used for collinear points)."""
    return (
        (np.minimum(o[..., 0], a[..., 0]) <= p[..., 0])
        & (p[..., 0] <= np.maximum(o[..., 0], a[..., 0]))
        & (np.minimum(o[..., 1], a[..., 1]) <= p[..., 1])
        & (p[..., 1] <= np.maximum(o[..., 1], a[..., 1]))
    )


def _cross_many(
    p0: NDArray[np.float64], p1: NDArray[np.float64], q0: NDArray[np.float64], q1: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """Closed segments p0-p1 and q0-q1 share a point; broadcasts over leading axes."""
    d1 = _cross(q0, q1, p0)
    d2 = _cross(q0, q1, p1)
    d3 = _cross(p0, p1, q0)
    d4 = _cross(p0, p1, q1)
    proper = (((d1 > 0) & (d2 < 0)) | ((d1 < 0) & (d2 > 0))) & (((d3 > 0) & (d4 < 0)) | ((d3 < 0) & (d4 > 0)))
    touch = (
        ((d1 == 0) & _on_box(q0, q1, p0))
        | ((d2 == 0) & _on_box(q0, q1, p1))
        | ((d3 == 0) & _on_box(p0, p1, q0))
        | ((d4 == 0) & _on_box(p0, p1, q1))
    )
    return np.asarray(proper | touch)


def _point_segment(p: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance (m) from point p to closed segment a-b; broadcasts over leading axes; a == b allowed."""
    ab = b - a
    den = np.sum(ab * ab, axis=-1)
    num = np.sum((p - a) * ab, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    foot = a + t[..., None] * ab
    return np.asarray(np.hypot(*np.moveaxis(p - foot, -1, 0)))


def segments_cross(p0: ArrayLike, p1: ArrayLike, q0: ArrayLike, q1: ArrayLike) -> bool:
    """True when the closed segments ``p0-p1`` and ``q0-q1`` (points (x, z), m) have a common point.

    Touching (an endpoint on the other segment) and collinear overlap count.  Floating-point orientation signs, no
    tolerance: segments closer than the rounding of the cross products (~1e-16 times the squared coordinates) may
    be reported as touching.
    """
    a, b, c, d = (_as_point(v, n) for v, n in ((p0, "p0"), (p1, "p1"), (q0, "q0"), (q1, "q1")))
    return bool(_cross_many(a, b, c, d))


def segment_distance(p0: ArrayLike, p1: ArrayLike, q0: ArrayLike, q1: ArrayLike) -> float:
    """Minimum distance (m) between the closed segments ``p0-p1`` and ``q0-q1`` in the plane; 0 if they cross.

    Each argument is a point (x, z) of shape (2,), m.  Degenerate segments (a point) are allowed.
    """
    a, b, c, d = (_as_point(v, n) for v, n in ((p0, "p0"), (p1, "p1"), (q0, "q0"), (q1, "q1")))
    if _cross_many(a, b, c, d):
        return 0.0
    return float(
        min(_point_segment(a, c, d), _point_segment(b, c, d), _point_segment(c, a, b), _point_segment(d, a, b))
    )


def segment_distances(starts: ArrayLike, targets: ArrayLike) -> NDArray[np.float64]:
    """Pairwise distances ``ε_ij`` (m) between the segments ``starts[i] -> targets[i]``.

    Parameters
    ----------
    starts:
        ``p̄_i(0)``, shape (n, 2), LFRF, m.
    targets:
        ``p̄_id``, shape (n, 2), LFRF, m: already assigned, e.g. ``slot_offsets[assign(starts, slot_offsets)]``.

    Returns
    -------
    eps:
        Shape (n, n), symmetric, m; ``eps[i, j] = 0`` when segments i and j cross or touch; ``inf`` on the diagonal.
        O(n^2) time and memory.
    """
    p, q = _as_pair(starts, targets, ("starts", "targets"))
    n = p.shape[0]
    pi, qi = p[:, None, :], q[:, None, :]
    pj, qj = p[None, :, :], q[None, :, :]
    dist = np.minimum.reduce(
        [_point_segment(pj, pi, qi), _point_segment(qj, pi, qi), _point_segment(pi, pj, qj), _point_segment(qi, pj, qj)]
    )
    dist = np.where(_cross_many(pi, qi, pj, qj), 0.0, dist)
    dist = np.minimum(dist, dist.T)  # exact symmetry
    dist[np.arange(n), np.arange(n)] = np.inf
    return np.asarray(dist)


def min_segment_distance(starts: ArrayLike, targets: ArrayLike) -> NDArray[np.float64]:
    """``ε̄_i = min_{j != i} ε_ij`` (m), shape (n,); ``inf`` when n == 1.  Arguments as :func:`segment_distances`."""
    return np.asarray(segment_distances(starts, targets).min(axis=1))


def avoidance_radius(eps_bar: ArrayLike, fraction: float = 0.45, c_max: float | None = None) -> NDArray[np.float64]:
    """Radius ``c_i`` (m) of the arc A_iB_i of the collision-avoidance region (paper, Section 2.3), shape (n,).

    ``c_i = min(fraction * ε̄_i, c_max)``.  The paper needs ``0 < c_i < ε̄_i / 2``, hence ``0 < fraction < 0.5``.

    Parameters
    ----------
    eps_bar:
        ``ε̄_i`` (m), shape (n,), from :func:`min_segment_distance`; each > 0 (``inf`` allowed with ``c_max``).
    fraction:
        Dimensionless, in (0, 0.5).
    c_max:
        Optional cap (m), > 0.  Needed when some ``ε̄_i`` is ``inf`` (a single follower).

    Raises
    ------
    ConfigError
        ``fraction`` outside (0, 0.5), ``c_max`` <= 0, ``eps_bar`` not 1-D, NaN, or ``inf`` without ``c_max``.
    AssumptionError
        Some ``ε̄_i <= 0``: segment i touches another one, so no positive radius exists.
    """
    if not (isinstance(fraction, (int, float)) and 0.0 < fraction < 0.5):
        raise ConfigError(f"fraction must be in (0, 0.5) so that 0 < c_i < eps_bar_i / 2, got {fraction!r}")
    if c_max is not None and not (isinstance(c_max, (int, float)) and math.isfinite(c_max) and c_max > 0):
        raise ConfigError(f"c_max must be a finite positive length in m or None, got {c_max!r}")
    eps = np.asarray(eps_bar, dtype=float)
    if eps.ndim != 1 or np.isnan(eps).any():
        raise ConfigError(f"eps_bar must be a 1-D array without NaN, got shape {eps.shape}")
    bad = np.flatnonzero(eps <= 0)
    if bad.size:
        raise AssumptionError(
            "segment distance eps_bar_i <= 0 for UAV(s) "
            + ", ".join(str(int(i) + 1) for i in bad[:_MAX_NAMED])
            + ": their segments touch another one, so 0 < c_i < eps_bar_i / 2 is impossible"
        )
    if c_max is None and np.isinf(eps).any():
        raise ConfigError("eps_bar has inf (no other segment, n == 1): give c_max to bound c_i")
    c = fraction * eps
    if c_max is not None:
        c = np.minimum(c, c_max)
    return np.asarray(c)
