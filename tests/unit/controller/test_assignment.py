"""Tests of ``controller.assignment``: Algorithm 1 and the segment geometry (paper Section 2.3).

Independent truths used here, all written in this file:

* ``_segments_meet``: exact orientation tests in rational arithmetic (``fractions.Fraction``), no tolerance;
* ``_reference_scan``: a plain transcription of Algorithm 1 (``math.atan2``, restart at step 2 after every match,
  no caching, no pseudo-angles), with a switch for the literal "restart at -x after a hop" reading;
* brute force over all permutations for the minimum total length; hand computations for the rest.
"""

from __future__ import annotations

import itertools
import math
import time
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from controller.assignment import (
    ASSIGNMENT_METHODS,
    DEFAULT_COLLINEAR_TOL,
    _ray_scan,
    assign,
    avoidance_radius,
    check_assumptions,
    min_segment_distance,
    segment_distance,
    segment_distances,
    segments_cross,
)
from controller.errors import AssumptionError, ConfigError

# Paper, Table 1 (inertial frame, m) and Section 4: p_l(0) = [10, 0] m.  LFRF positions are p_i(0) - p_l(0).
LEADER_P0 = np.array([10.0, 0.0])
TABLE1_P0 = np.array([[-8.0, -8.0], [-10.0, 4.0], [-12.0, 3.0], [-9.0, 12.0]])
TABLE1_D = np.array([[2.5, -5.0], [2.5, 5.0], [-2.5, 0.0], [-2.5, 10.0]])
TABLE1_LFRF = TABLE1_P0 - LEADER_P0

# docs/paper-notes.md, "Algorithm 1": the literal "Return 3" reading loops on this valid input (LFRF, m).
NOTES_UAVS = np.array([[0.0, 0.0], [-1.0, 10.0]])
NOTES_SLOTS = np.array([[0.5, -20.0], [0.6, -21.0]])

PROPERTY_SETTINGS = settings(
    max_examples=300,
    deadline=None,  # timing varies on shared machines; the examples are small
    database=None,  # no .hypothesis folder in the work tree
    derandomize=True,  # the same examples on every run (CI reproducibility)
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)


# ----------------------------------------------------------------------------------------------------------------
# independent truths
# ----------------------------------------------------------------------------------------------------------------


def _orient(a, b, c) -> int:
    """Sign of (b - a) x (c - a), exact (floats are converted to rationals without rounding)."""
    ax, az, bx, bz, cx, cz = (Fraction(float(v)) for v in (a[0], a[1], b[0], b[1], c[0], c[1]))
    v = (bx - ax) * (cz - az) - (bz - az) * (cx - ax)
    return (v > 0) - (v < 0)


def _within_box(a, b, p) -> bool:
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def _segments_meet(p0, p1, q0, q1) -> bool:
    """Closed segments p0-p1 and q0-q1 share a point (proper crossing, touching or collinear overlap); exact."""
    d1, d2 = _orient(q0, q1, p0), _orient(q0, q1, p1)
    d3, d4 = _orient(p0, p1, q0), _orient(p0, p1, q1)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return True
    return (
        (d1 == 0 and _within_box(q0, q1, p0))
        or (d2 == 0 and _within_box(q0, q1, p1))
        or (d3 == 0 and _within_box(p0, p1, q0))
        or (d4 == 0 and _within_box(p0, p1, q1))
    )


def _meeting_pairs(starts, targets) -> list[tuple[int, int]]:
    """1-based pairs (i, j), i < j, of follower segments starts[i] -> targets[i] that share a point."""
    n = len(starts)
    return [
        (i + 1, j + 1)
        for i, j in itertools.combinations(range(n), 2)
        if _segments_meet(starts[i], targets[i], starts[j], targets[j])
    ]


class _ScanLoopsError(Exception):
    """The reference scan came back to a state it had already been in during one round."""


def _reference_scan(starts, slots, *, restart_on_hop: bool = False) -> tuple[list[int], list[int]]:
    """Algorithm 1 transcribed step by step; returns (slot of each follower, 1-based followers in match order).

    Angles clockwise from -x: atan2(dz, -dx) mod 2π.  After a match the scan restarts at step 2 (lowest remaining
    follower, ray along -x).  After a hop to another follower the ray keeps its direction (rotating ray), or, with
    ``restart_on_hop``, restarts along -x (the literal reading).  Followers met at the same angle: the ray passes to
    the farthest one.  Raises _ScanLoopsError when a state repeats within a round.
    """
    n = len(starts)
    sorted_uavs = sorted(range(n), key=lambda i: (starts[i][1], i))
    uavs_left, slots_left = set(range(n)), set(range(n))
    result, match_order = [-1] * n, []
    while uavs_left:
        pivot = next(i for i in sorted_uavs if i in uavs_left)
        theta = 0.0
        seen: set[tuple[int, float]] = set()
        while True:
            if (pivot, theta) in seen:
                raise _ScanLoopsError(f"pivot {pivot + 1} at direction {theta:.6f} rad again")
            seen.add((pivot, theta))
            best = None
            candidates = [("uav", j, starts[j]) for j in uavs_left if j != pivot]
            candidates += [("slot", j, slots[j]) for j in slots_left]
            for kind, j, p in candidates:
                dx, dz = p[0] - starts[pivot][0], p[1] - starts[pivot][1]
                angle = math.atan2(dz, -dx) % (2 * math.pi)
                sweep = (angle - theta) % (2 * math.pi)
                if sweep > 2 * math.pi - 1e-12:  # on the ray itself, rounded below 2π
                    sweep = 0.0
                key = (round(sweep, 12), -math.hypot(dx, dz))  # same angle: the farthest follower
                if best is None or key < best[0]:
                    best = (key, kind, j, angle)
            assert best is not None
            _, kind, j, angle = best
            if kind == "slot":
                result[pivot] = j
                match_order.append(pivot + 1)
                uavs_left.discard(pivot)
                slots_left.discard(j)
                break
            pivot, theta = j, (0.0 if restart_on_hop else angle)
    return result, match_order


def _brute_force_min_length(starts, slots) -> tuple[int, ...]:
    """Permutation of least total Euclidean length, by enumeration (n <= 8)."""
    n = len(starts)
    return min(
        itertools.permutations(range(n)),
        key=lambda perm: sum(math.dist(starts[i], slots[perm[i]]) for i in range(n)),
    )


# ----------------------------------------------------------------------------------------------------------------
# paper Table 1 and the notes' counter-example
# ----------------------------------------------------------------------------------------------------------------


def test_table1_ray_scan_gives_identity_in_the_notes_order():
    # Truth: docs/paper-notes.md hand check (sort by z: UAV1, UAV3, UAV2, UAV4; matches UAV4->d4, UAV2->d2,
    # UAV3->d3, UAV1->d1).  Exact integers, no tolerance.
    check_assumptions(TABLE1_LFRF, TABLE1_D)
    np.testing.assert_array_equal(assign(TABLE1_LFRF, TABLE1_D), [0, 1, 2, 3])
    reference, match_order = _reference_scan(TABLE1_LFRF.tolist(), TABLE1_D.tolist())
    assert reference == [0, 1, 2, 3]
    assert match_order == [4, 2, 3, 1]
    # the literal reading happens to give the same on Table 1
    assert _reference_scan(TABLE1_LFRF.tolist(), TABLE1_D.tolist(), restart_on_hop=True)[0] == [0, 1, 2, 3]


def test_table1_hungarian_is_also_identity():
    # Truth: enumeration of all 24 permutations; the minimum total length (79.59 m) is the identity as well.
    np.testing.assert_array_equal(assign(TABLE1_LFRF, TABLE1_D, method="hungarian"), [0, 1, 2, 3])
    assert _brute_force_min_length(TABLE1_LFRF.tolist(), TABLE1_D.tolist()) == (0, 1, 2, 3)
    np.testing.assert_array_equal(assign(TABLE1_LFRF, TABLE1_D, method="index"), [0, 1, 2, 3])


def test_table1_segment_distances():
    # Truth, by hand: the closest pair is UAV2's start (-20, 4) to UAV3's segment (-22, 3) -> (-2.5, 0); its
    # direction is (19.5, -3), the offset (2, 1), so eps_23 = |19.5*1 + 3*2| / sqrt(19.5^2 + 3^2) = 25.5/sqrt(389.25)
    # = 1.2925 m (the notes: 1.29 m).  Projection parameter 36/389.25 is in [0, 1].  Tolerance 1e-12 relative.
    targets = TABLE1_D[assign(TABLE1_LFRF, TABLE1_D)]
    eps = segment_distances(TABLE1_LFRF, targets)
    expected_23 = 25.5 / math.sqrt(389.25)
    np.testing.assert_allclose(eps[1, 2], expected_23, rtol=1e-12)
    np.testing.assert_array_equal(eps, eps.T)
    assert np.all(np.isinf(np.diag(eps)))
    for i, j in itertools.permutations(range(4), 2):  # same as the scalar function, 1e-12 relative
        np.testing.assert_allclose(
            eps[i, j], segment_distance(TABLE1_LFRF[i], targets[i], TABLE1_LFRF[j], targets[j]), rtol=1e-12
        )
    eps_bar = min_segment_distance(TABLE1_LFRF, targets)
    np.testing.assert_allclose(eps_bar[[1, 2]], expected_23, rtol=1e-12)
    assert np.all(eps_bar >= expected_23 * (1 - 1e-12))  # eps_23 is the smallest pair distance
    c = avoidance_radius(eps_bar)  # default fraction 0.45
    np.testing.assert_allclose(c, 0.45 * eps_bar, rtol=1e-15)
    assert np.all((c > 0) & (c < eps_bar / 2))


def test_notes_counter_example_literal_reading_loops():
    # Truth: docs/paper-notes.md; with "restart at -x after a hop" the ray hops UAV1 -> UAV2 -> UAV1 -> ...
    check_assumptions(NOTES_UAVS, NOTES_SLOTS)  # a valid input
    with pytest.raises(_ScanLoopsError):
        _reference_scan(NOTES_UAVS.tolist(), NOTES_SLOTS.tolist(), restart_on_hop=True)


def test_notes_counter_example_rotating_ray_ends_without_crossing():
    # Truth, by hand (angles clockwise from -x): from UAV1 (0, 0) the first hit is UAV2 at 84.3 deg; about UAV2 the
    # next hit is UAV1 again, at 84.3 + 180 deg; about UAV1 slot 2 (0.6, -21) at 268.36 deg comes before slot 1
    # (0.5, -20) at 268.57 deg.  So UAV1 -> slot 2, then UAV2 -> slot 1.  Crossing check is exact.
    slot = assign(NOTES_UAVS, NOTES_SLOTS)
    np.testing.assert_array_equal(slot, [1, 0])
    assert _reference_scan(NOTES_UAVS.tolist(), NOTES_SLOTS.tolist())[0] == [1, 0]
    assert _meeting_pairs(NOTES_UAVS.tolist(), NOTES_SLOTS[slot].tolist()) == []


def test_loop_guard_raises_instead_of_looping():
    # Only Assumption 2 fails here: three slots (collinear among themselves, which is allowed) inside the triangle of
    # the starts.  The rotating ray walks round the triangle UAV1 -> UAV2 -> UAV3 -> UAV1 forever (by hand: the
    # next vertex is always met before the slots).  The guard of the private scan must raise; assign() rejects the
    # input earlier, through Assumption 2.
    uavs = np.array([[0.0, -4.0], [0.0, 3.0], [3.0, -4.0]])
    slots = np.array([[1.0, -2.0], [1.0, -1.0], [1.0, 0.0]])
    with pytest.raises(AssumptionError, match="does not end"):
        _ray_scan(uavs, slots)
    with pytest.raises(_ScanLoopsError):
        _reference_scan(uavs.tolist(), slots.tolist())
    with pytest.raises(AssumptionError, match="Assumption 2"):
        assign(uavs, slots, method="ray_scan_published")
    # ray_scan breaks the undefined scan's ties by the squared-length order instead
    np.testing.assert_array_equal(assign(uavs, slots), assign(uavs, slots, method="capt"))
    for method in ("hungarian", "index"):  # these need no assumption
        assert sorted(assign(uavs, slots, method=method).tolist()) == [0, 1, 2]


def test_collinear_starts_are_passed_through():
    # Assumption 3 allows three collinear starts.  UAVs 1, 2, 3 on the line z = x + 10, slots off every line.
    # Truth: the reference scan (ray passes to the farthest of the followers met at once); exact crossing check.
    uavs = np.array([[-10.0, 0.0], [-11.0, -1.0], [-12.0, -2.0], [-3.0, 7.5]])
    slots = np.array([[1.0, 3.3], [2.0, -4.1], [1.5, 11.7], [3.0, 0.2]])
    check_assumptions(uavs, slots)
    slot = assign(uavs, slots)
    assert slot.tolist() == _reference_scan(uavs.tolist(), slots.tolist())[0]
    assert _meeting_pairs(uavs.tolist(), slots[slot].tolist()) == []


# ----------------------------------------------------------------------------------------------------------------
# properties on random valid configurations
# ----------------------------------------------------------------------------------------------------------------


@st.composite
def configurations(draw):
    """(starts, slots): starts in a box behind, slots in a box ahead, sometimes far above or below (LFRF, m)."""
    n = draw(st.integers(min_value=1, max_value=8))
    if draw(st.booleans()):  # integer grid: exact collinear starts / slots, hits on the tolerance checks
        coord = st.integers(min_value=-6, max_value=6).map(float)
        xs_start = st.integers(min_value=-12, max_value=-1).map(float)
        xs_slot = st.integers(min_value=0, max_value=6).map(float)
    else:
        coord = st.floats(min_value=-40.0, max_value=40.0, allow_nan=False, allow_subnormal=False)
        xs_start = st.floats(min_value=-60.0, max_value=-0.5, allow_nan=False, allow_subnormal=False)
        xs_slot = st.floats(min_value=0.0, max_value=30.0, allow_nan=False, allow_subnormal=False)
    z_offset = draw(st.sampled_from([0.0, 0.0, 80.0, -80.0]))  # slots level with, far above or far below
    starts = np.array([[draw(xs_start), draw(coord)] for _ in range(n)])
    slots = np.array([[draw(xs_slot), draw(coord) + z_offset] for _ in range(n)])
    return starts, slots


def _valid(starts, slots) -> bool:
    try:
        check_assumptions(starts, slots)
    except AssumptionError:
        return False
    return True


@pytest.mark.slow  # a few hundred hypothesis examples
@PROPERTY_SETTINGS
@given(configurations())
def test_ray_scan_ends_is_a_permutation_without_crossings(config):
    # Truths: exact segment predicate; the plain reference transcription of Algorithm 1 (same result exactly).
    starts, slots = config
    assume(_valid(starts, slots))
    slot = assign(starts, slots)
    n = len(starts)
    assert slot.dtype.kind == "i" and slot.shape == (n,)
    assert sorted(slot.tolist()) == list(range(n))
    assert _meeting_pairs(starts.tolist(), slots[slot].tolist()) == []
    assert slot.tolist() == _reference_scan(starts.tolist(), slots.tolist())[0]
    if n > 1:  # then eps_bar_i > 0 and a radius 0 < c_i < eps_bar_i / 2 exists
        eps_bar = min_segment_distance(starts, slots[slot])
        assert np.all(eps_bar > 0)
        c = avoidance_radius(eps_bar, fraction=0.49)
        assert np.all((c > 0) & (c < eps_bar / 2))


@pytest.mark.slow  # a few hundred hypothesis examples
@PROPERTY_SETTINGS
@given(configurations())
def test_hungarian_is_a_permutation_without_crossings(config):
    # Truths: exact segment predicate; brute-force minimum total length for n <= 6 (tolerance 1e-9 m on the total).
    starts, slots = config
    assume(_valid(starts, slots))
    slot = assign(starts, slots, method="hungarian")
    n = len(starts)
    assert sorted(slot.tolist()) == list(range(n))
    assert _meeting_pairs(starts.tolist(), slots[slot].tolist()) == []
    if n > 6:  # 7! and 8! permutations take too long here
        return
    best = _brute_force_min_length(starts.tolist(), slots.tolist())
    total = sum(math.dist(starts[i], slots[slot[i]]) for i in range(n))
    assert total <= sum(math.dist(starts[i], slots[best[i]]) for i in range(n)) + 1e-9


@PROPERTY_SETTINGS
@given(configurations())
def test_capt_keeps_every_pair_in_order_and_apart_under_synchronised_motion(config):
    # Truths: brute-force minimum total squared length for n <= 6; the pairwise optimality condition
    # (p_i - p_j) . (g_i - g_j) >= 0 (an exact identity of the swap, checked to 1e-9 m^2 of rounding on
    # products of 1e2-m numbers); and, sampled along synchronised straight-line motion at 201 values of s,
    # the separation >= min(start separation, slot separation) / sqrt(2) (module docstring), to 1e-9 m.
    starts, slots = config
    assume(_valid(starts, slots))
    slot = assign(starts, slots, method="capt")
    n = len(starts)
    assert sorted(slot.tolist()) == list(range(n))
    goals = slots[slot]
    dp = starts[:, None, :] - starts[None, :, :]
    dg = goals[:, None, :] - goals[None, :, :]
    assert np.all(np.einsum("ijk,ijk->ij", dp, dg) >= -1e-9)
    if n > 1:
        off = ~np.eye(n, dtype=bool)
        bound = min(np.linalg.norm(dp, axis=2)[off].min(), np.linalg.norm(dg, axis=2)[off].min()) / math.sqrt(2.0)
        for s_ in np.linspace(0.0, 1.0, 201):
            x = (1.0 - s_) * starts + s_ * goals
            d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)[off]
            assert d.min() >= bound - 1e-9
    if n <= 6:
        total = sum(math.dist(starts[i], goals[i]) ** 2 for i in range(n))
        best = min(
            sum(math.dist(starts[i], slots[p[i]]) ** 2 for i in range(n)) for p in itertools.permutations(range(n))
        )
        assert total <= best + 1e-9


def test_capt_keeps_a_lane_in_order_where_hungarian_ties():
    # Three starts in one row behind each other and three slots in a row ahead of them (a lane): every
    # assignment has the same total length, but only the order-keeping one has the least squared length.
    starts = np.array([[-30.0, 0.0], [-25.0, 0.0], [-20.0, 0.0]])
    slots = np.array([[-10.0, 0.0], [-5.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(assign(starts, slots, method="capt"), [0, 1, 2])


_SEG_COORD = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False, allow_subnormal=False)
_POINT = st.tuples(_SEG_COORD, _SEG_COORD)


@PROPERTY_SETTINGS
@given(_POINT, _POINT, _POINT, _POINT)
def test_segment_distance_brackets_a_sampled_distance(p0, p1, q0, q1):
    # Truth: distances from N + 1 evenly spaced points of p0-p1 to q0-q1 (point-to-segment by projection, written
    # here).  The distance along p0-p1 is 1-Lipschitz in arc length, so the sampled minimum is at most
    # |p1 - p0| / (2N) above the true one.  Plus 1e-9 m for rounding.
    n_samples = 400
    a, b, c, d = (np.array(v) for v in (p0, p1, q0, q1))
    t = np.linspace(0.0, 1.0, n_samples + 1)[:, None]
    samples = a + t * (b - a)
    cd = d - c
    den = float(cd @ cd)
    s = np.clip(((samples - c) @ cd) / den, 0.0, 1.0)[:, None] if den > 0 else np.zeros((n_samples + 1, 1))
    sampled = float(np.min(np.linalg.norm(samples - (c + s * cd), axis=1)))
    got = segment_distance(a, b, c, d)
    assert got <= sampled + 1e-9
    assert got >= sampled - np.linalg.norm(b - a) / (2 * n_samples) - 1e-9
    # the float predicate agrees with the exact one except within rounding of touching (1e-9 m here)
    meet_float, meet_exact = segments_cross(a, b, c, d), _segments_meet(p0, p1, q0, q1)
    if meet_float:
        assert got == 0.0
    if meet_exact:
        assert got <= 1e-9
    if got > 1e-9:
        assert not meet_float and not meet_exact


# ----------------------------------------------------------------------------------------------------------------
# segment geometry by hand
# ----------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("p0", "p1", "q0", "q1", "expected", "meet"),
    [
        ((0, 0), (1, 0), (0, 1), (1, 1), 1.0, False),  # parallel, facing
        ((0, 0), (1, 0), (2, 1), (3, 1), math.sqrt(2.0), False),  # parallel, offset: corner (1,0)-(2,1)
        ((0, 0), (2, 2), (0, 2), (2, 0), 0.0, True),  # proper crossing at (1, 1)
        ((0, 0), (2, 0), (1, 1), (1, 3), 1.0, False),  # endpoint (1, 1) to interior point (1, 0)
        ((0, 0), (2, 0), (1, 0), (1, 3), 0.0, True),  # T: endpoint on the interior
        ((0, 0), (1, 0), (2, 0), (3, 0), 1.0, False),  # collinear, disjoint
        ((0, 0), (2, 0), (1, 0), (3, 0), 0.0, True),  # collinear, overlapping
        ((0, 0), (0, 1), (3, 5), (3, 9), 5.0, False),  # endpoints (0,1)-(3,5): 3-4-5 triangle
        ((1, 1), (1, 1), (0, 0), (2, 0), 1.0, False),  # a point above a segment
        ((0, 0), (4, 0), (1, 3), (3, 1), 1.0, False),  # skew: endpoint (3, 1) to interior (3, 0)
    ],
)
def test_segment_distance_by_hand(p0, p1, q0, q1, expected, meet):
    # Tolerance 1e-12 m absolute (all values are exact or sqrt(2)).
    assert segment_distance(p0, p1, q0, q1) == pytest.approx(expected, abs=1e-12)
    assert segment_distance(q0, q1, p0, p1) == pytest.approx(expected, abs=1e-12)
    assert segments_cross(p0, p1, q0, q1) is meet
    assert segments_cross(q1, q0, p1, p0) is meet


def test_segment_distances_single_follower_and_radius_cap():
    eps = segment_distances([[-1.0, 0.0]], [[1.0, 0.0]])
    assert eps.shape == (1, 1) and np.isinf(eps[0, 0])
    eps_bar = min_segment_distance([[-1.0, 0.0]], [[1.0, 0.0]])
    with pytest.raises(ConfigError, match="c_max"):
        avoidance_radius(eps_bar)
    np.testing.assert_array_equal(avoidance_radius(eps_bar, c_max=0.5), [0.5])
    np.testing.assert_array_equal(avoidance_radius([1.0, 4.0], fraction=0.25, c_max=0.5), [0.25, 0.5])


# ----------------------------------------------------------------------------------------------------------------
# assumption violations: AssumptionError naming the UAVs / slots (1-based)
# ----------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("starts", "slots", "expected"),
    [
        # Assumption 2: UAV 2 at x = 5 is ahead of slots 1 (x = 2) and 2 (x = 3)
        ([[-1.0, 0.0], [5.0, 1.0]], [[2.0, 0.0], [3.0, 5.0]], ["Assumption 2", "UAV 2 (5, 1)", "slot 1 (2, 0)"]),
        # Assumption 2 on the boundary: max x of the starts equal to min x of the slots
        ([[-1.0, 0.0], [1.0, 7.0]], [[1.0, -3.0], [3.0, 5.0]], ["Assumption 2", "UAV 2 (1, 7)", "slot 1 (1, -3)"]),
        # Assumption 3: slot 1 (1, 3) on the line z = x + 2 through UAV 1 (-2, 0) and UAV 2 (-1, 1)
        (
            [[-2.0, 0.0], [-1.0, 1.0]],
            [[1.0, 3.0], [2.0, -5.0]],
            ["Assumption 3", "slot 1 (1, 3)", "UAV 1 (-2, 0)", "UAV 2 (-1, 1)"],
        ),
        # Assumption 3, the other way round (lambda < 0: the slot beyond UAV 1, not between the UAVs)
        (
            [[-1.0, 1.0], [-2.0, 0.0]],
            [[2.0, -5.0], [1.0, 3.0]],
            ["Assumption 3", "slot 2 (1, 3)", "UAV 1 (-1, 1)", "UAV 2 (-2, 0)"],
        ),
        # Assumption 3: UAV 1 (-1, -2) on the line z = x - 1 through slot 1 (1, 0) and slot 2 (2, 1)
        (
            [[-1.0, -2.0], [-2.0, 5.0]],
            [[1.0, 0.0], [2.0, 1.0]],
            ["Assumption 3", "UAV 1 (-1, -2)", "slot 1 (1, 0)", "slot 2 (2, 1)"],
        ),
        # coinciding starts and coinciding slots
        (
            [[-1.0, 0.0], [-3.0, 2.0], [-1.0, 0.0]],
            [[1.0, 0.0], [2.0, 3.0], [4.0, -7.0]],
            ["UAV 1", "UAV 3", "coincide"],
        ),
        ([[-1.0, 0.0], [-3.0, 2.0]], [[2.0, 3.0], [2.0, 3.0]], ["slot 1", "slot 2", "coincide"]),
    ],
)
def test_violations_name_the_points(starts, slots, expected):
    for call in (
        lambda: check_assumptions(starts, slots),
        lambda: assign(starts, slots, method="ray_scan_published"),
    ):
        with pytest.raises(AssumptionError) as info:
            call()
        for text in expected:
            assert text in str(info.value)


def test_collinearity_tolerance():
    # DEFAULT_COLLINEAR_TOL is a relative measure (the sine of the off-line angle).  Slot 1 is moved off the line
    # z = x + 2 through the two starts by a distance delta (m); lengths here are ~3 m.
    starts = [[-2.0, 0.0], [-1.0, 1.0]]
    for delta, ok in ((1e-14, False), (1e-6, True)):
        slots = [[1.0, 3.0 + delta], [2.0, -5.0]]
        if ok:
            check_assumptions(starts, slots)
        else:
            with pytest.raises(AssumptionError, match="slot 1"):
                check_assumptions(starts, slots)
    # a looser tolerance rejects the 1e-6 m offset: sine ~ 1e-6 / (3 * sqrt(2)) ~ 2.4e-7 <= 1e-6
    with pytest.raises(AssumptionError, match="Assumption 3"):
        check_assumptions(starts, [[1.0, 3.0 + 1e-6], [2.0, -5.0]], tol=1e-6)
    assert 0 < DEFAULT_COLLINEAR_TOL < 1e-9


def test_hungarian_and_index_do_not_require_the_assumptions():
    starts = [[-1.0, 0.0], [5.0, 1.0]]  # Assumption 2 fails
    slots = [[3.0, 5.0], [2.0, 0.0]]
    np.testing.assert_array_equal(assign(starts, slots, method="index"), [0, 1])
    # by hand: sqrt(41) + sqrt(10) = 9.57 m for [0, 1] against 3 + sqrt(20) = 7.47 m for [1, 0]
    np.testing.assert_array_equal(assign(starts, slots, method="hungarian"), [1, 0])


# ----------------------------------------------------------------------------------------------------------------
# configuration errors
# ----------------------------------------------------------------------------------------------------------------


def test_unknown_method_names_the_value_and_the_allowed_ones():
    with pytest.raises(ConfigError) as info:
        assign(TABLE1_LFRF, TABLE1_D, method="greedy")
    for text in ("'greedy'", *ASSIGNMENT_METHODS):
        assert text in str(info.value)
    with pytest.raises(ConfigError):
        assign(TABLE1_LFRF, TABLE1_D, method=None)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("starts", "slots"),
    [
        (np.zeros((3, 3)), np.zeros((3, 3))),  # three columns
        (np.zeros(4), np.zeros(4)),  # 1-D
        (np.zeros((0, 2)), np.zeros((0, 2))),  # no follower
        (TABLE1_LFRF, TABLE1_D[:3]),  # one slot short
        ([[-1.0, np.nan]], [[1.0, 0.0]]),  # NaN
        ([[-1.0, 0.0]], [[np.inf, 0.0]]),  # inf
        ([["a", "b"]], [[1.0, 0.0]]),  # not numeric
    ],
)
@pytest.mark.parametrize("method", ASSIGNMENT_METHODS)
def test_bad_inputs_raise_config_error(starts, slots, method):
    with pytest.raises(ConfigError):
        assign(starts, slots, method=method)


def test_bad_parameters_raise_config_error():
    with pytest.raises(ConfigError):
        check_assumptions(TABLE1_LFRF, TABLE1_D, tol=-1e-3)
    with pytest.raises(ConfigError):
        check_assumptions(TABLE1_LFRF, TABLE1_D, tol=float("nan"))
    for fraction in (0.0, 0.5, 0.6, -0.1):
        with pytest.raises(ConfigError, match="fraction"):
            avoidance_radius([1.0, 2.0], fraction=fraction)
    for c_max in (0.0, -1.0, float("inf")):
        with pytest.raises(ConfigError, match="c_max"):
            avoidance_radius([1.0, 2.0], c_max=c_max)
    with pytest.raises(ConfigError):
        avoidance_radius([[1.0, 2.0]])
    with pytest.raises(ConfigError):
        avoidance_radius([1.0, float("nan")])
    with pytest.raises(AssumptionError, match="UAV"):  # touching segments: no positive radius
        avoidance_radius([1.0, 0.0])
    with pytest.raises(ConfigError):
        segment_distance((0, 0), (1, 0, 0), (0, 1), (1, 1))
    with pytest.raises(ConfigError):
        segment_distances(np.zeros((2, 2)), np.zeros((3, 2)))


# ----------------------------------------------------------------------------------------------------------------
# size
# ----------------------------------------------------------------------------------------------------------------


def _float_crossings(starts, targets) -> int:
    """Number of properly crossing or touching pairs, vectorised float orientation tests (written here)."""
    p, q = starts[:, None, :], targets[:, None, :]
    r, s = starts[None, :, :], targets[None, :, :]

    def orient(a, b, c):
        return np.sign(
            (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])
        )

    meet = (orient(r, s, p) * orient(r, s, q) <= 0) & (orient(p, q, r) * orient(p, q, s) <= 0)
    np.fill_diagonal(meet, False)
    return int(meet.sum() // 2)


def test_thousand_followers_quickly_and_without_crossings():
    # 1000 followers in a 200 m x 200 m box behind, 1000 slots in a 100 m x 200 m box ahead (seeded).  The ray scan
    # with its assumption check took ~0.18 s on the development machine; 3 s is a loose bound for slow CI.
    rng = np.random.default_rng(2024)
    n = 1000
    starts = np.column_stack([rng.uniform(-200.0, -1.0, n), rng.uniform(-100.0, 100.0, n)])
    slots = np.column_stack([rng.uniform(0.0, 100.0, n), rng.uniform(-100.0, 100.0, n)])
    t0 = time.perf_counter()
    slot = assign(starts, slots)
    elapsed = time.perf_counter() - t0
    assert sorted(slot.tolist()) == list(range(n))
    assert _float_crossings(starts, slots[slot]) == 0
    assert elapsed < 3.0, f"ray scan with n = 1000 took {elapsed:.2f} s"
