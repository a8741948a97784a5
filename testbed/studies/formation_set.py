"""The formation set: formations a user would fly, beyond the paper's Table 1.

Each entry is a plain scenario built from a few numbers a user would write: slots of a familiar
shape (column, V, grid, ring, rows, square, echelon), starts where a user would put them (the same
shape further back, a stack, a scatter), and one condition changed at a time (leader speed, climb,
descent, manoeuvre, distance, speed mismatch, graph, mixed initial states).  Everything not named
keeps the scenario defaults, so the set measures the defaults, not a tuning per formation.
Exact lattices are kept exact (no jitter): lanes of collinear starts and slots are what users write.

:func:`formation_set` returns them in a fixed order; ``formation suite`` flies them on both plants
and writes the table of ``docs/formations.md``.  The one jittered grid draws from a fixed seed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from fdm_bridge import RealismOptions, TrimError, load_airframe, trim_simplified
from testbed.scenario.spec import FollowerSpec, GraphSpec, LeaderSpec, Scenario

__all__ = ["formation_set", "formation_names", "random_formation", "MIXING", "FORMATION_DURATION_S"]

FORMATION_DURATION_S = 60.0
"""Every flight of the set lasts this long [s]."""

_LEADER_X0 = 10.0


def _tree(n: int, branching: int = 2) -> GraphSpec:
    """Follower 1 hears the leader, follower i >= 2 hears ``(i - 2) // branching + 1``."""
    return GraphSpec(pinned=(1,), edges=tuple(((i - 2) // branching + 1, i) for i in range(2, n + 1)))


def _scenario(
    name: str,
    description: str,
    starts_lfrf: Sequence[Sequence[float]] | np.ndarray,
    slots: Sequence[Sequence[float]] | np.ndarray,
    *,
    airspeed: float | Sequence[float] = 30.0,
    gamma: float | Sequence[float] = 0.0,
    leader_velocity: tuple[float, float] = (30.0, 0.0),
    sine: tuple[tuple[float, float], float] = ((0.0, 0.1), 0.2),
    graph: GraphSpec | None = None,
    origin_altitude_m: float = 300.0,
) -> Scenario:
    """A scenario from starts relative to the leader's start (LFRF) and slots, both (n, 2) [m]."""
    starts = np.asarray(starts_lfrf, dtype=float)
    n = len(starts)
    speeds = np.broadcast_to(np.asarray(airspeed, dtype=float), (n,))
    gammas = np.broadcast_to(np.asarray(gamma, dtype=float), (n,))
    leader = LeaderSpec(
        initial_position_m=(_LEADER_X0, 0.0),
        velocity_mps=leader_velocity,
        sine_amplitude_mps=sine[0],
        sine_omega_rad_s=sine[1],
    )
    followers = tuple(
        FollowerSpec(
            position_m=(float(s[0] + _LEADER_X0), float(s[1])),
            slot_m=(float(d[0]), float(d[1])),
            airspeed_mps=float(v),
            gamma_rad=float(g),
        )
        for s, d, v, g in zip(starts, np.asarray(slots, dtype=float), speeds, gammas)
    )
    return Scenario(
        name=name,
        description=description,
        followers=followers,
        duration_s=FORMATION_DURATION_S,
        origin_altitude_m=origin_altitude_m,
        leader=leader,
        graph=graph if graph is not None else _tree(n),
    )


def _shifted(points: np.ndarray, dx: float, dz: float = 0.0) -> np.ndarray:
    return np.asarray(points, dtype=float) + np.array([dx, dz])


def _diamond() -> tuple[np.ndarray, np.ndarray]:
    """Table 1's starts (relative to the leader's start) and slots."""
    starts = np.array([[-8.0, -8.0], [-10.0, 4.0], [-12.0, 3.0], [-9.0, 12.0]]) - np.array([_LEADER_X0, 0.0])
    slots = np.array([[2.5, -5.0], [2.5, 5.0], [-2.5, 0.0], [-2.5, 10.0]])
    return starts, slots


def _column(n: int, spacing: float) -> np.ndarray:
    return np.array([[-spacing * k, 0.0] for k in range(n)])


def _vee(n: int, dx: float, dz: float) -> np.ndarray:
    """A V opening backwards, apex slot in front, arms alternating up and down."""
    pts = [[0.0, 0.0]]
    for k in range(1, n):
        arm = (k + 1) // 2
        pts.append([-dx * arm, dz * arm * (1 if k % 2 else -1)])
    return np.array(pts[:n])


def _grid(rows: int, cols: int, dx: float, dz: float) -> np.ndarray:
    return np.array([[-dx * c, dz * (r - (rows - 1) / 2)] for r in range(rows) for c in range(cols)])


def _ring(n: int, radius: float) -> np.ndarray:
    a = 2.0 * math.pi * np.arange(n) / n
    return np.column_stack([radius * np.cos(a), radius * np.sin(a)])


def _stack(n: int, dz: float, x: float) -> np.ndarray:
    return np.array([[x, dz * (k - (n - 1) / 2)] for k in range(n)])


def _builders() -> list[Callable[[], Scenario]]:
    d_starts, d_slots = _diamond()

    def column_six() -> Scenario:
        slots = _column(6, 4.0)
        return _scenario(
            "column_six", "a column of six 4 m apart, from the same column 25 m back", _shifted(slots, -25.0), slots
        )

    def column_from_stack() -> Scenario:
        slots = _column(5, 4.0)
        return _scenario(
            "column_from_stack",
            "a column of five from a vertical stack 3 m apart, 30 m back",
            _stack(5, 3.0, -40.0),
            slots,
        )

    def wide_vee_eight() -> Scenario:
        slots = _vee(8, 4.0, 4.0)
        return _scenario(
            "wide_vee_eight",
            "a wide V of eight (4 m back, 4 m out per step) from a stack 3 m apart",
            _stack(8, 3.0, -35.0),
            slots,
        )

    def vee_five_shifted() -> Scenario:
        slots = _vee(5, 3.0, 3.0)
        return _scenario("vee_five_shifted", "a V of five from the same V 20 m back", _shifted(slots, -20.0), slots)

    def grid_three_by_four() -> Scenario:
        slots = _grid(3, 4, 4.0, 4.0)
        return _scenario(
            "grid_three_by_four",
            "a 3 x 4 grid, 4 m pitch, from the same grid 25 m back",
            _shifted(slots, -25.0),
            slots,
            graph=_tree(12, 3),
        )

    def grid_jittered() -> Scenario:
        rng = np.random.default_rng(11)
        slots = _grid(3, 3, 4.0, 4.0) + rng.uniform(-0.2, 0.2, (9, 2))
        starts = _grid(3, 3, 4.0, 4.0) + rng.uniform(-0.2, 0.2, (9, 2)) - np.array([25.0, 0.0])
        return _scenario(
            "grid_jittered",
            "a 3 x 3 grid jittered by +-0.2 m (seeded), from a jittered copy 25 m back: nearly collinear lanes",
            starts,
            slots,
        )

    def ring_eight() -> Scenario:
        slots = _ring(8, 6.0)
        return _scenario(
            "ring_eight", "a ring of eight, radius 6 m, from the same ring 25 m back", _shifted(slots, -25.0), slots
        )

    def two_rows_sixteen() -> Scenario:
        slots = _grid(2, 8, 4.0, 6.0)
        return _scenario(
            "two_rows_sixteen",
            "two rows of eight, 4 m pitch, 6 m apart, from the same 30 m back",
            _shifted(slots, -40.0),
            slots,
            graph=_tree(16, 3),
        )

    def echelon_six() -> Scenario:
        slots = np.array([[-3.0 * k, -3.0 * k] for k in range(6)])
        starts = np.array([[-30.0 - 2.0 * k, 4.0 * ((k * 7) % 6) - 10.0] for k in range(6)])
        return _scenario("echelon_six", "an echelon of six from a scatter 30-40 m back", starts, slots)

    def leader_25() -> Scenario:
        return _scenario(
            "leader_25",
            "Table 1 with the leader at 25 m/s",
            d_starts,
            d_slots,
            airspeed=25.0,
            leader_velocity=(25.0, 0.0),
        )

    def leader_35() -> Scenario:
        return _scenario(
            "leader_35",
            "Table 1 with the leader at 35 m/s",
            d_starts,
            d_slots,
            airspeed=35.0,
            leader_velocity=(35.0, 0.0),
        )

    def climbing() -> Scenario:
        return _scenario(
            "climbing",
            "Table 1 with the leader climbing at 2 m/s",
            d_starts,
            d_slots,
            gamma=math.atan2(2.0, 30.0),
            leader_velocity=(30.0, 2.0),
        )

    def descending() -> Scenario:
        return _scenario(
            "descending",
            "Table 1 with the leader descending at 2 m/s",
            d_starts,
            d_slots,
            gamma=-math.atan2(2.0, 30.0),
            leader_velocity=(30.0, -2.0),
            origin_altitude_m=400.0,
        )

    def descending_25() -> Scenario:
        slots = _vee(5, 3.0, 3.0)
        return _scenario(
            "descending_25",
            "a V of five from a stack, the leader descending at 1.5 m/s at 25 m/s",
            _stack(5, 3.0, -25.0),
            slots,
            airspeed=25.0,
            gamma=-math.atan2(1.5, 25.0),
            leader_velocity=(25.0, -1.5),
            origin_altitude_m=400.0,
        )

    def manoeuvre() -> Scenario:
        return _scenario(
            "manoeuvre",
            "Table 1 with a stronger leader manoeuvre, 1.0 sin(0.5 t) m/s vertically",
            d_starts,
            d_slots,
            sine=((0.0, 1.0), 0.5),
        )

    def surge() -> Scenario:
        return _scenario(
            "surge",
            "Table 1 with the leader's speed varying, 1.0 sin(0.3 t) m/s along x",
            d_starts,
            d_slots,
            sine=((1.0, 0.0), 0.3),
        )

    def far_behind() -> Scenario:
        return _scenario("far_behind", "Table 1 with every start 80 m further back", _shifted(d_starts, -80.0), d_slots)

    def just_behind_fast() -> Scenario:
        return _scenario(
            "just_behind_fast",
            "Table 1's slots, each start 4 m behind its slot, flying 33 m/s",
            _shifted(d_slots, -4.0),
            d_slots,
            airspeed=33.0,
        )

    def tight_square() -> Scenario:
        slots = np.array([[0.0, 0.0], [0.0, 2.0], [-2.0, 0.0], [-2.0, 2.0]])
        return _scenario("tight_square", "a 2 m square from the same square 15 m back", _shifted(slots, -15.0), slots)

    def chain_graph() -> Scenario:
        slots = _vee(6, 3.0, 3.0)
        starts = _stack(6, 3.0, -28.0)
        chain = GraphSpec(pinned=(1,), edges=tuple((i, i + 1) for i in range(1, 6)))
        return _scenario(
            "chain_graph",
            "a V of six from a stack, pure chain graph leader -> 1 -> ... -> 6",
            starts,
            slots,
            graph=chain,
        )

    def all_pinned() -> Scenario:
        slots = _vee(6, 3.0, 3.0)
        starts = _stack(6, 3.0, -28.0)
        return _scenario(
            "all_pinned",
            "a V of six from a stack, every follower hears the leader",
            starts,
            slots,
            graph=GraphSpec(pinned=tuple(range(1, 7))),
        )

    def mixed_states() -> Scenario:
        return _scenario(
            "mixed_states",
            "Table 1 with mixed initial airspeeds (27-33 m/s) and flight-path angles (+-0.05 rad)",
            d_starts,
            d_slots,
            airspeed=(27.0, 33.0, 31.0, 28.5),
            gamma=(0.05, -0.05, 0.03, -0.02),
        )

    def climbing_fast_mixed() -> Scenario:
        slots = _vee(5, 3.0, 3.0)
        return _scenario(
            "climbing_fast_mixed",
            "a V of five from a stack, leader at 34 m/s climbing 1.5 m/s, mixed airspeeds 32-36 m/s",
            _stack(5, 3.0, -30.0),
            slots,
            airspeed=(32.0, 36.0, 34.0, 33.0, 35.0),
            gamma=0.04,
            leader_velocity=(34.0, 1.5),
        )

    # The second group: formations of the same kinds with other numbers, first flown as a check kept apart
    # from the rules above; three of its failures (a leader above 36 m/s on JSBSim, a start near its slot, a
    # leader accelerating at t = 0) led to rules 5-7 of testbed/plan/derived_defaults.py and the start margin.
    vee6 = _vee(6, 5.0, 2.5)
    rng = np.random.default_rng(3)
    scatter = np.column_stack([rng.uniform(-45.0, -25.0, 6), rng.uniform(-12.0, 12.0, 6)])

    def vee_six_scatter() -> Scenario:
        return _scenario("vee_six_scatter", "a V of six (5 m back, 2.5 m out) from a seeded scatter", scatter, vee6)

    def column_five_at_28() -> Scenario:
        slots = _column(5, 5.0)
        return _scenario(
            "column_five_at_28",
            "a column of five 5 m apart, 30 m back, leader at 28 m/s",
            _shifted(slots, -30.0),
            slots,
            airspeed=28.0,
            leader_velocity=(28.0, 0.0),
        )

    def grid_two_by_four_from_stack() -> Scenario:
        return _scenario(
            "grid_two_by_four_from_stack",
            "a 2 x 4 grid, 5 m pitch, from a vertical stack 3.5 m apart",
            _stack(8, 3.5, -40.0),
            _grid(2, 4, 5.0, 5.0),
        )

    def ring_six_from_column() -> Scenario:
        return _scenario(
            "ring_six_from_column",
            "a ring of six, radius 5 m, from a column 4 m apart 30 m back",
            _column(6, 4.0) - np.array([30.0, 0.0]),
            _ring(6, 5.0),
        )

    def rows_twenty() -> Scenario:
        slots = _grid(2, 10, 4.5, 4.5)
        return _scenario(
            "rows_twenty",
            "two rows of ten, 4.5 m pitch, from the same 30 m back",
            _shifted(slots, -30.0),
            slots,
            graph=_tree(20, 3),
        )

    def rows_twenty_four_tight() -> Scenario:
        slots = _grid(2, 12, 3.0, 3.0)
        return _scenario(
            "rows_twenty_four_tight",
            "two rows of twelve, 3 m pitch, from the same 20 m back",
            _shifted(slots, -20.0),
            slots,
            graph=_tree(24, 3),
        )

    def column_eight_from_stack() -> Scenario:
        return _scenario(
            "column_eight_from_stack",
            "a column of eight 3 m apart from a stack 2.5 m apart",
            _stack(8, 2.5, -30.0),
            _column(8, 3.0),
        )

    def leader_22() -> Scenario:
        return _scenario(
            "leader_22",
            "Table 1 with the leader at 22 m/s",
            d_starts,
            d_slots,
            airspeed=22.0,
            leader_velocity=(22.0, 0.0),
        )

    def leader_38() -> Scenario:
        return _scenario(
            "leader_38",
            "Table 1 with the leader at 38 m/s",
            d_starts,
            d_slots,
            airspeed=38.0,
            leader_velocity=(38.0, 0.0),
        )

    def leader_40_vee() -> Scenario:
        return _scenario(
            "leader_40_vee",
            "the V of six 25 m back, leader at 40 m/s",
            _shifted(vee6, -25.0),
            vee6,
            airspeed=40.0,
            leader_velocity=(40.0, 0.0),
        )

    def climbing_3() -> Scenario:
        return _scenario(
            "climbing_3",
            "the V of six 25 m back, leader climbing at 3 m/s",
            _shifted(vee6, -25.0),
            vee6,
            gamma=math.atan2(3.0, 30.0),
            airspeed=math.hypot(30.0, 3.0),
            leader_velocity=(30.0, 3.0),
        )

    def descending_1_5() -> Scenario:
        return _scenario(
            "descending_1_5",
            "the V of six 22 m back, leader descending at 1.5 m/s",
            _shifted(vee6, -22.0),
            vee6,
            gamma=-math.atan2(1.5, 30.0),
            airspeed=math.hypot(30.0, 1.5),
            leader_velocity=(30.0, -1.5),
        )

    def manoeuvre_0_6() -> Scenario:
        return _scenario(
            "manoeuvre_0_6",
            "Table 1 with a 0.6 sin(0.4 t) m/s vertical manoeuvre",
            d_starts,
            d_slots,
            sine=((0.0, 0.6), 0.4),
        )

    def speed_sine() -> Scenario:
        return _scenario(
            "speed_sine",
            "Table 1 with the leader's speed varying 1.5 sin(0.3 t) m/s (0.45 m/s^2 at t = 0)",
            d_starts,
            d_slots,
            sine=((1.5, 0.0), 0.3),
        )

    def far_behind_70() -> Scenario:
        return _scenario("far_behind_70", "the V of six 70 m back", _shifted(vee6, -70.0), vee6)

    def near_slots() -> Scenario:
        return _scenario("near_slots", "the V of six, each start 0.5 m behind its slot", _shifted(vee6, -0.5), vee6)

    def behind_fast_32() -> Scenario:
        return _scenario(
            "behind_fast_32", "the V of six 6 m back, flying 32 m/s", _shifted(vee6, -6.0), vee6, airspeed=32.0
        )

    def tight_triangle() -> Scenario:
        tri = np.array([[0.0, 0.0], [-2.5, 1.5], [-2.5, -1.5]])
        return _scenario("tight_triangle", "a triangle 2.5 m back, 3 m wide, from 15 m back", _shifted(tri, -15.0), tri)

    def chain_vee() -> Scenario:
        return _scenario(
            "chain_vee",
            "the V of six 20 m back and 2 m up, pure chain graph",
            _shifted(vee6, -20.0, 2.0),
            vee6,
            graph=GraphSpec(pinned=(1,), edges=tuple((i, i + 1) for i in range(1, 6))),
        )

    def pinned_vee() -> Scenario:
        return _scenario(
            "pinned_vee",
            "the V of six 20 m back and 2 m down, every follower hears the leader",
            _shifted(vee6, -20.0, -2.0),
            vee6,
            graph=GraphSpec(pinned=tuple(range(1, 7))),
        )

    def mixed_airspeeds() -> Scenario:
        return _scenario(
            "mixed_airspeeds", "Table 1 with airspeeds 28-32 m/s", d_starts, d_slots, airspeed=(29.0, 31.5, 28.0, 32.0)
        )

    def mixed_gammas() -> Scenario:
        return _scenario(
            "mixed_gammas",
            "Table 1 with flight-path angles +-0.03 rad",
            d_starts,
            d_slots,
            gamma=(0.02, -0.03, 0.01, -0.02),
        )

    def descending_3() -> Scenario:
        return _scenario(
            "descending_3",
            "the V of six 25 m back, leader descending at 3 m/s (zero thrust brakes at 0.03 m/s^2)",
            _shifted(vee6, -25.0),
            vee6,
            gamma=-math.atan2(3.0, 30.0),
            airspeed=math.hypot(30.0, 3.0),
            leader_velocity=(30.0, -3.0),
            origin_altitude_m=500.0,
        )

    return [
        column_six,
        column_from_stack,
        wide_vee_eight,
        vee_five_shifted,
        grid_three_by_four,
        grid_jittered,
        ring_eight,
        two_rows_sixteen,
        echelon_six,
        leader_25,
        leader_35,
        climbing,
        descending,
        descending_25,
        manoeuvre,
        surge,
        far_behind,
        just_behind_fast,
        tight_square,
        chain_graph,
        all_pinned,
        mixed_states,
        climbing_fast_mixed,
        vee_six_scatter,
        column_five_at_28,
        grid_two_by_four_from_stack,
        ring_six_from_column,
        rows_twenty,
        rows_twenty_four_tight,
        column_eight_from_stack,
        leader_22,
        leader_38,
        leader_40_vee,
        climbing_3,
        descending_1_5,
        manoeuvre_0_6,
        speed_sine,
        far_behind_70,
        near_slots,
        behind_fast_32,
        tight_triangle,
        chain_vee,
        pinned_vee,
        mixed_airspeeds,
        mixed_gammas,
        descending_3,
    ]


def formation_set() -> list[Scenario]:
    """The formations, in a fixed order (46 of them: 23, then a second group of 23; see the module docstring)."""
    return [build() for build in _builders()]


MIXING = {"light": (1000, 1.5, 0.02), "heavy": (5000, 3.0, 0.05)}
"""Random formations' start mixing: (stream base, airspeed spread [m/s], flight-path spread [rad]).  Light: the
airspeeds and the flight-path angles are each spread, or not, with even odds; heavy: both always."""


RANDOM_ALTITUDE_M = 400.0
"""The random formations' origin altitude [m above sea level]."""
TRIM_THRUST_MARGIN_N = 1.0
"""A random start is redrawn unless its straight-flight trim needs this much thrust above zero and below the
maximum [N] (the two plants' trims agree far closer than this: the airframes are matched)."""
TRIM_ALPHA_MARGIN_RAD = 0.02
"""... and an angle of attack this far below the stall angle [rad]."""
REDRAWS = 20
"""Redraws of an untrimmable start before it takes the leader's own airspeed and flight-path angle."""


def trimmable(speed_mps: float, gamma_rad: float, altitude_m: float) -> bool:
    """The straight flight (V, gamma) at ``altitude_m`` trims on the simplified plant inside the margins
    (:data:`TRIM_THRUST_MARGIN_N`, :data:`TRIM_ALPHA_MARGIN_RAD`), the realism of JSBSim's default (stall on)."""
    realism = RealismOptions()
    try:
        t = trim_simplified(float(speed_mps), float(gamma_rad), altitude_m, realism=realism)
    except TrimError:
        return False
    thrust_max = load_airframe().thrust_max_n
    return (
        TRIM_THRUST_MARGIN_N <= t.thrust_n <= thrust_max - TRIM_THRUST_MARGIN_N
        and abs(t.alpha_rad) <= realism.stall_alpha0_rad - TRIM_ALPHA_MARGIN_RAD
    )


def trimmable_starts(
    speeds: np.ndarray,
    gammas: np.ndarray,
    leader_speed_mps: float,
    leader_gamma_rad: float,
    altitude_m: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """``speeds`` [m/s] and ``gammas`` [rad] (n,) with every start that cannot be trimmed (:func:`trimmable`)
    drawn again, from ``rng`` (its own stream, so that the formations whose starts all trim are the ones drawn
    before this rule), uniformly between the leader's state and the drawn one; after :data:`REDRAWS` tries it
    takes the leader's state."""
    speeds, gammas = np.array(speeds, dtype=float), np.array(gammas, dtype=float)
    for i in range(speeds.size):
        v, g = speeds[i], gammas[i]
        tries = 0
        while not trimmable(v, g, altitude_m):
            tries += 1
            if tries > REDRAWS:
                v, g = leader_speed_mps, leader_gamma_rad
                break
            f = float(rng.uniform(0.0, 1.0))
            v = leader_speed_mps + f * (speeds[i] - leader_speed_mps)
            g = leader_gamma_rad + f * (gammas[i] - leader_gamma_rad)
        speeds[i], gammas[i] = v, g
    return speeds, gammas


def random_formation(k: int, mixing: str = "light") -> Scenario:
    """The ``k``-th random formation (seeded by k and ``mixing``, the same on every call): kind V, column,
    grid, ring, echelon or the diamond (by k mod 6); 3-9 followers 2.5-6 m apart; starts shifted, stacked or
    scattered 10-60 m back; a leader at 21-42 m/s, climbing or descending up to 2.5 m/s in a third of them,
    with a sine up to 0.8 m/s along x or z; a tree, chain or all-pinned graph; start airspeeds and
    flight-path angles spread about the leader's as ``mixing`` says (:data:`MIXING`).  Kept apart from the
    rules of testbed/plan/derived_defaults.py: they were fixed before these were first flown."""
    base, speed_spread, gamma_spread = MIXING[mixing]
    rng = np.random.default_rng(base + k)
    kind = ["vee", "column", "grid", "ring", "echelon", "diamond"][k % 6]
    n = int(rng.integers(3, 10))
    sp = float(rng.uniform(2.5, 6.0))
    if kind == "vee":
        slots = _vee(n, sp, sp * rng.uniform(0.5, 1.2))
    elif kind == "column":
        slots = _column(n, sp)
    elif kind == "grid":
        rows = int(rng.integers(2, 4))
        slots = _grid(rows, math.ceil(n / rows), sp, sp)
        n = len(slots)
    elif kind == "ring":
        slots = _ring(n, sp * n / (2 * math.pi) + 2.0)
    elif kind == "echelon":
        slots = np.array([[-sp * i, -sp * 0.8 * i] for i in range(n)])
    else:
        slots, n = _diamond()[1], 4
    start_kind = ["shifted", "stack", "scatter"][int(rng.integers(0, 3))]
    back = float(rng.uniform(10.0, 60.0))
    if start_kind == "shifted":
        starts = _shifted(slots, -back, float(rng.uniform(-3, 3)))
    elif start_kind == "stack":
        starts = _stack(n, float(rng.uniform(2.5, 4.0)), -back - 10.0)
    else:
        starts = np.column_stack([rng.uniform(-back - 20, -back, n), rng.uniform(-3 * n, 3 * n, n)])
    V = float(rng.uniform(21.0, 42.0))
    vz = float(rng.choice([0.0, 0.0, rng.uniform(-2.0, 2.5)]))
    amp = float(rng.choice([0.1, 0.1, rng.uniform(0.2, 0.8)]))
    axis = int(rng.integers(0, 2))
    sine = ((amp, 0.0) if axis == 0 else (0.0, amp), float(rng.uniform(0.1, 0.5)))

    def spread(width: float) -> np.ndarray:
        on = rng.choice([0.0, 1.0]) if mixing == "light" else 1.0
        return on * rng.uniform(-width, width, n)

    redraw = np.random.default_rng((base + k, 1))  # its own stream: formations that trim are drawn as before
    tries = 0
    while not trimmable(math.hypot(V, vz), math.atan2(vz, V), RANDOM_ALTITUDE_M):  # the leader's climb or descent
        tries += 1
        if tries > REDRAWS:
            vz = 0.0  # level flight; a leader that still does not trim fails test_every_random_start_and_leader_trims
            break
        vz *= float(redraw.uniform(0.0, 1.0))
    speeds = V * math.hypot(1, vz / V) + spread(speed_spread)
    gammas = math.atan2(vz, V) + spread(gamma_spread)
    speeds, gammas = trimmable_starts(speeds, gammas, math.hypot(V, vz), math.atan2(vz, V), RANDOM_ALTITUDE_M, redraw)
    graph = [
        None,
        GraphSpec(pinned=(1,), edges=tuple((i, i + 1) for i in range(1, n))),
        GraphSpec(pinned=tuple(range(1, n + 1))),
    ][int(rng.integers(0, 3))]
    return _scenario(
        f"random_{mixing}_{k}",
        f"random {kind} of {n}, {start_kind} starts {back:.0f} m back, leader {V:.1f} m/s climbing {vz:.2f} m/s",
        starts,
        slots,
        airspeed=tuple(speeds),
        gamma=tuple(gammas),
        leader_velocity=(V, vz),
        sine=sine,
        graph=graph if graph is not None else _tree(n),
        origin_altitude_m=RANDOM_ALTITUDE_M,
    )


def formation_names() -> list[str]:
    """Names of :func:`formation_set`, in order."""
    return [s.name for s in formation_set()]
