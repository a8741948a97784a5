"""Generated formations of any size: starts behind, slots ahead, the paper's Assumptions 2-3 holding.

Layout, in the leader-fixed frame (LFRF: x forward, z up, metres from the virtual leader); see
:func:`formation_points`:

* n *levels*, level k at height ``(k - (n - 1) / 2) * pitch`` (centred on the leader), in column
  ``k mod cols``, the columns ``spacing_m`` apart in x: a staggered (sheared) grid.  The pitch is
  ``min(spacing_m, 7.5 sqrt(n) / (n - 1))`` m, so the formation spans at most +-3.75 sqrt(n) m in z
  (+-60 m for n = 256), and there are as many columns as keep one column's points ``spacing_m``
  apart vertically: any two starts (or slots) are about ``spacing_m`` = 3 m apart, 3 collision radii.
* the slots' block straddles the leader (x in [-depth / 2, depth / 2], depth = (cols - 1) spacing);
  each start is its slot moved back by ``lead_m`` = 20 m (raised to depth + spacing_m if the block is
  deeper, so that Assumption 2, max x of the starts < min x of the slots, holds).  The paths are
  parallel, one level pitch apart, and each is about ``lead_m`` long (the controller's relative speed
  cap is 3 m/s).
* every point is jittered, uniformly in +-``jitter`` (0.1) of the column pitch in x and of the level
  pitch in z, by a seeded :class:`numpy.random.Generator`: exact lattices are full of collinear
  triples, which Assumption 3 forbids (no slot on a line through two starts, no start on a line
  through two slots).  A draw that still breaks an assumption
  (:func:`controller.assignment.check_assumptions`) is replaced by the next draw of the stream.

Why levels and not a plain rows x columns grid: Algorithm 1 matches, round after round, the
follower and the slot on the upper bridge between the two point sets, so on a grid translated
forward it does not pair cell with cell; it pairs the rows' points out of order and some paths end up
touching (segment distance 0 for n = 256).  With one point per level it pairs level k with level k
(the tests check it), and the segment distances are the level pitch less the jitter.  That pitch is
as large as it can be: every path crosses the vertical line between the starts and the slots
(Assumption 2), so n paths within a height H are at most H / (n - 1) apart (0.47 m for n = 256 in
+-60 m; eps_bar = 0.38 m there, c_i = 0.17 m).

Everything else is the paper's: 30 m/s level flight, the virtual leader p_l(0) = [10, 0] m,
p_l_dot = [30, 0.1 sin(0.2 t)] m/s (or without the sine), input limits, rates and envelope at their
defaults.  The origin is 400 m above sea level so the lowest follower is far above the envelope's
minimum height.  The communication graph is a k-ary spanning tree rooted at the leader: only
follower 1 hears the leader, follower i >= 2 hears follower ``(i - 2) // k + 1``.

Flown on the simplified plant for 40 s (seed 0): n = 16, 64 and 256 all converge (0.5 m) in 11-11.5 s,
minimum separation 3.1 / 2.6 / 2.5 m, no prescribed-performance or region violation.
"""

from __future__ import annotations

import math

import numpy as np

from controller.assignment import check_assumptions
from controller.errors import AssumptionError, ConfigError
from testbed.scenario.spec import FollowerSpec, GraphSpec, LeaderSpec, Scenario
from testbed.scenario.validation import validate

__all__ = ["generate_formation", "formation_points", "lattice_shape", "tree_graph"]

PAPER_LEADER = LeaderSpec()
"""The paper's leader: p_l(0) = [10, 0] m, p_l_dot = [30, 0.1 sin(0.2 t)] m/s."""

_MAX_DRAWS = 100


def tree_graph(n: int, branching: int = 3) -> GraphSpec:
    """The k-ary tree: follower 1 hears the leader, follower i >= 2 hears ``(i - 2) // k + 1``.

    Every follower has a directed path from the leader (depth ``~log_k n``); only follower 1 is pinned.
    """
    if n < 1:
        raise ConfigError(f"n = {n!r}: must be an integer >= 1")
    if branching < 1:
        raise ConfigError(f"branching = {branching!r}: must be an integer >= 1")
    return GraphSpec(pinned=(1,), edges=tuple(((i - 2) // branching + 1, i) for i in range(2, n + 1)))


def lattice_shape(n: int, spacing_m: float = 3.0, half_height_per_sqrt_n_m: float = 3.75) -> tuple[float, int]:
    """(level pitch [m], number of columns) of the staggered lattice of :func:`formation_points`.

    The pitch is ``min(spacing_m, 2 a sqrt(n) / (n - 1))`` with ``a = half_height_per_sqrt_n_m``, so the
    formation spans at most ``+-a sqrt(n)`` in z; the columns are as many as make one column's points
    at least ``spacing_m`` apart vertically.
    """
    if n < 2:
        return float(spacing_m), 1
    pitch = min(float(spacing_m), 2.0 * half_height_per_sqrt_n_m * math.sqrt(n) / (n - 1))
    return pitch, max(1, math.ceil(spacing_m / pitch - 1e-9))


def formation_points(
    n: int,
    seed: int = 0,
    spacing_m: float = 3.0,
    lead_m: float = 20.0,
    jitter: float = 0.1,
    half_height_per_sqrt_n_m: float = 3.75,
) -> tuple[np.ndarray, np.ndarray]:
    """Starts and slots in the LFRF, each (n, 2) [m], satisfying Assumptions 2 and 3.

    Args:
        n: number of followers, >= 1.
        seed: seeds the jitter (``numpy.random.default_rng(seed)``).
        spacing_m: the smallest distance between two starts (and two slots) before jitter [m], > 0:
            the column pitch in x, and the vertical gap within a column.
        lead_m: forward shift from a start to its slot [m]; raised to the lattice depth plus one
            spacing if it is smaller (Assumption 2).
        jitter: half-width of the uniform jitter, as a fraction of the column pitch in x and of the
            level pitch in z, in (0, 0.25].
        half_height_per_sqrt_n_m: the formation spans at most +-this times sqrt(n) in z [m], > 0.

    Raises:
        ConfigError: an argument out of range.
        AssumptionError: no jitter out of 100 draws met the assumptions (not seen in practice).
    """
    if isinstance(n, bool) or not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ConfigError(f"n = {n!r}: must be an integer >= 1")
    for name, value in (
        ("spacing_m", spacing_m),
        ("lead_m", lead_m),
        ("half_height_per_sqrt_n_m", half_height_per_sqrt_n_m),
    ):
        if not (math.isfinite(value) and value > 0.0):
            raise ConfigError(f"{name} = {value!r}: must be a finite number > 0")
    if not (0.0 < jitter <= 0.25):
        raise ConfigError(f"jitter = {jitter!r}: must be in (0, 0.25] (a fraction of the pitches)")
    n = int(n)
    pitch, cols = lattice_shape(n, spacing_m, half_height_per_sqrt_n_m)
    depth = (cols - 1) * spacing_m
    lead = max(float(lead_m), depth + spacing_m)
    level = np.arange(n)
    # level k: height (k - (n - 1) / 2) pitch, column k mod cols; the slots' block straddles the leader
    # (x in [-depth / 2, depth / 2]), the starts are the same points moved back by lead
    slot_grid = np.column_stack([depth / 2.0 - (level % cols) * spacing_m, (level - (n - 1) / 2.0) * pitch])
    start_grid = slot_grid - np.array([lead, 0.0])
    rng = np.random.default_rng(seed)
    half = np.array([jitter * spacing_m, jitter * pitch])
    last: AssumptionError | None = None
    for _ in range(_MAX_DRAWS):
        starts = start_grid + rng.uniform(-half, half, size=(n, 2))
        slots = slot_grid + rng.uniform(-half, half, size=(n, 2))
        try:
            check_assumptions(starts, slots)
        except AssumptionError as exc:
            last = exc
            continue
        return starts, slots
    raise AssumptionError(f"no jitter out of {_MAX_DRAWS} draws met Assumptions 2-3 (n = {n}): {last}")


def _xz(point: np.ndarray) -> tuple[float, float]:
    """One (x, z) row as a pair of Python floats."""
    x, z = point
    return float(x), float(z)


def generate_formation(
    n: int,
    seed: int = 0,
    spacing_m: float = 3.0,
    *,
    lead_m: float = 20.0,
    jitter: float = 0.1,
    half_height_per_sqrt_n_m: float = 3.75,
    leader_sine: bool = True,
    branching: int = 3,
    duration_s: float = 60.0,
    origin_altitude_m: float = 400.0,
    airspeed_mps: float = 30.0,
    name: str | None = None,
) -> Scenario:
    """A valid, flyable formation of ``n`` followers as a resolved :class:`Scenario`.

    Starts and slots from :func:`formation_points` (LFRF; the starts are written inertial, p_i(0) =
    p_l(0) + start), all at ``airspeed_mps`` in level flight; the paper's leader (``leader_sine=False``
    drops its 0.1 sin(0.2 t) climb); the :func:`tree_graph` with ``branching`` children per follower;
    Algorithm 1 (``ray_scan``) assigns the slots.  The result passes :func:`testbed.scenario.spec.validate`.

    Args: as :func:`formation_points`, and
        leader_sine: keep the paper's sine in the leader's vertical velocity.
        branching: k of the k-ary communication tree, >= 1.
        duration_s: flight length [s].
        origin_altitude_m: altitude of z = 0 above sea level [m] (400 m: the lowest follower of
            n = 256 flies about 340 m above ground).
        airspeed_mps: every follower's initial airspeed [m/s] (the leader flies 30 m/s).
        name: scenario name; default ``generated_n<n>_s<seed>``.
    """
    starts, slots = formation_points(
        n,
        seed=seed,
        spacing_m=spacing_m,
        lead_m=lead_m,
        jitter=jitter,
        half_height_per_sqrt_n_m=half_height_per_sqrt_n_m,
    )
    leader = PAPER_LEADER if leader_sine else LeaderSpec(sine_amplitude_mps=(0.0, 0.0), sine_omega_rad_s=0.0)
    p0 = np.asarray(leader.initial_position_m)
    followers = tuple(
        FollowerSpec(
            position_m=_xz(p0 + s),
            slot_m=_xz(d),
            airspeed_mps=float(airspeed_mps),
            gamma_rad=0.0,
        )
        for s, d in zip(starts, slots)
    )
    scenario = Scenario(
        name=name or f"generated_n{int(n)}_s{int(seed)}",
        description=(
            f"generated by testbed.studies.formation_generator.generate_formation(n={int(n)}, seed={int(seed)}, "
            f"spacing_m={spacing_m:g}): jittered grids, starts ~{lead_m:g} m behind their slots, "
            f"{branching}-ary communication tree"
        ),
        followers=followers,
        seed=int(seed),
        duration_s=float(duration_s),
        origin_altitude_m=float(origin_altitude_m),
        leader=leader,
        assignment="ray_scan",
        graph=tree_graph(int(n), branching),
    )
    validate(scenario, scenario.name)
    return scenario.resolved()
