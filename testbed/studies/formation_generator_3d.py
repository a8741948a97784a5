"""Generated 3-D formations for acceptance (issue 23): a leader path, a formation shape and starts, from a seed.

:func:`generate_formation_3d` draws, from ``numpy.random.default_rng(seed)``:

* **the path** (:data:`PATH_KINDS`): a turn (90-180 deg), an orbit (one circle), an S-turn (two opposite turns of
  60-90 deg), a climbing or a descending turn (90-180 deg at 1-2 m/s), or a waypoint path with two 90 deg corners;
  speed V in [22, 35] m/s, radius R in [150, 600] m, every turn banking at most :data:`LEADER_BANK_FRACTION` of the
  35 deg limit, R >= V^2 / (0.95 g tan(35 deg)); a random initial course; a first straight of 40 s
  (:data:`~testbed.studies.acceptance_3d.CONVERGE_BY_S`, when the acceptance starts judging the turns) plus half
  the roll-in, so that the first roll-in begins after 40 s, and a last one of :data:`END_STRAIGHT_S` plus half the
  roll-out (a waypoint path's legs as much longer).
* **the shape** (:data:`SHAPES`): V, diamond, echelon, line abreast, column, box, stacked; 3 to 16 followers.
  Slots are ``spacing_m`` apart (:func:`slot_spacing`): 5 collision radii, and at least the airframe's span plus
  two collision radii (2.9 m + 2 m for the Aerosonde), so that wingtips clear by two radii; every slot behind the
  leader (x <= -spacing).
* **the starts**: each follower's slot moved by one offset common to the formation (4-14 m back, up to +-6 m across
  and +-3 m up) and its own jitter (+-:data:`START_JITTER_FRACTION` of the spacing per axis), at most
  :data:`MAX_START_OFFSET_M` = 20 m from its slot; its course one offset common to the formation (within 20 deg of
  the leader's) plus its own jitter (:func:`course_jitter`: neighbours cannot close to the collision radius within
  the lateral loop's reaction, :func:`testbed.plan.preflight.start_horizon_s`).  The common offsets keep the paths
  start -> slot nearly parallel, one spacing apart, so they do not touch; a draw whose 3-D paths pass closer than
  two collision radii, or whose starts flown straight come within one (the ``start_crossing`` finding), is
  replaced by the next one.
* **the radius and the roll against the formation**: the formation's widest slot must fly the turn inside the speed
  band and the bank limit (the pre-flight turn findings, :func:`testbed.plan.preflight.check_turns`); in a roll ramp
  a slot |d| from the leader feels omega_L' |d| across its track, omega_L' = g phi_rate / V whatever the radius, so
  the path's bank rate starts at :data:`ROLL_SHARE` tan(35 deg) V / |d|_max (at most 15 deg/s) and at most
  :func:`acceleration_bank_rate` (there the slot's speed changes at d_y omega_L', which the airframe must fly
  within half its idle-thrust deceleration and full-thrust acceleration: the ``turn_acceleration`` finding); then
  the radius is raised by 10 % and the bank rate lowered by 10 % per step until
  :func:`testbed.plan.flight_plan.plan_flight` has no risky turn finding (a path too short for its rolls raises the
  radius alone), up to 600 m, else the draw is replaced.

The result is a resolved, validated :class:`~testbed.scenario.spec.Scenario` that loads (its resolved dump round-trips)
and plans (``docs/three-d.md``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Literal

import numpy as np

from controller.errors import ConfigError
from fdm_bridge import environment_at, load_airframe
from testbed.plan.flight_plan import plan_flight
from testbed.plan.nominal import nominal_airframe
from testbed.plan.preflight import (
    ACCELERATION_MARGIN,
    closest_approach,
    slot_authority,
    start_horizon_s,
    start_velocities,
)
from testbed.plan.three_d import assign_3d, segment_distances_3d
from testbed.scenario.leader_path import G, LeaderPathSpec, PathLimits, SegmentSpec
from testbed.scenario.spec import FollowerSpec, LeaderSpec, LimitsSpec, Scenario
from testbed.scenario.validation import validate
from testbed.studies.acceptance_3d import CONVERGE_BY_S
from testbed.studies.formation_generator import tree_graph

__all__ = [
    "PATH_KINDS",
    "SHAPES",
    "MAX_START_OFFSET_M",
    "START_JITTER_FRACTION",
    "course_jitter",
    "acceleration_bank_rate",
    "LEADER_BANK_FRACTION",
    "slot_spacing",
    "shape_slots",
    "generate_formation_3d",
]

PATH_KINDS: tuple[str, ...] = ("turn", "orbit", "s_turn", "climbing_turn", "descending_turn", "waypoints")
SHAPES: tuple[str, ...] = ("v", "diamond", "echelon", "line_abreast", "column", "box", "stacked")
MAX_START_OFFSET_M = 20.0
"""No start further than this from its slot [m] (the issue's 20 m)."""
MAX_COURSE_OFFSET_RAD = math.radians(20.0)
"""No start course further than this from the leader's initial course [rad] (the issue's 20 deg): the formation's
common course offset is drawn within it, each follower's own jitter (:func:`course_jitter`) added."""
START_JITTER_FRACTION = 0.15
"""Each start's own jitter, per axis, as a fraction of the slot spacing (the paths stay >= 0.7 spacing apart)."""
LEADER_BANK_FRACTION = 0.95
"""The leader's own turns bank at most this fraction of tan(35 deg) (the slots outside the turn bank more)."""
SPACING_COLLISION_RADII = 5.0
"""Slot spacing in collision radii (before the span rule of :func:`slot_spacing`)."""
BANK_LIMIT_RAD = math.radians(35.0)
ROLL_SHARE = 0.5
"""The leader's roll ramps are made gentle enough that a slot |d| from the leader (horizontally) banks at most this
fraction of tan(35 deg) for the ramp's omega_L' x R d alone: omega_L' = g phi_rate / V in a ramp (tan(phi) ramps at
phi_rate), so phi_rate <= ROLL_SHARE tan(35 deg) V / |d| (at most the path's default 15 deg/s).  Independent of the
radius: a wide rotating formation needs a gentle roll, not a wide turn."""
_MAX_DRAWS = 50
END_STRAIGHT_S = 8.0
"""The straight after the last turn [s], past its roll-out."""


def course_jitter(speed_mps: float, spacing_m: float, collision_radius_m: float) -> float:
    """Each follower's own start-course jitter [rad] (+- this about the formation's common course): two neighbours
    start at least (1 - 2 START_JITTER_FRACTION) spacing apart and, courses 2 j apart, close at most at
    2 V sin(j) <= 2 V j; flown straight for the lateral loop's reaction T
    (:func:`testbed.plan.preflight.start_horizon_s`, 4.5 s) they must keep the collision radius:
    j = ((1 - 2 START_JITTER_FRACTION) spacing - r) / (2 V T) (0.45 deg at 35 m/s, 0.72 deg at 22 m/s with the
    Aerosonde's 5 m spacing).  Measured without it (courses drawn each within +-20 deg): neighbours 5 m apart on
    courses 40 deg apart close at 16 m/s and collide in the first second."""
    gap = (1.0 - 2.0 * START_JITTER_FRACTION) * spacing_m - collision_radius_m
    return max(0.0, gap) / (2.0 * speed_mps * start_horizon_s())


def acceleration_bank_rate(
    speed_mps: float, radius_m: float, reach_y_m: float, climb_mps: float, nominal, thrust_max_n: float
) -> float:
    """The leader's bank rate [rad/s] at which no slot of a rotating formation, |d_y| <= ``reach_y_m`` across the
    leader's track, asks for more than ACCELERATION_MARGIN of the airframe's along-track authority in a roll ramp:
    there its speed V_L (1 + d_y / R) changes at d_y omega_L', omega_L' = g phi_rate / V, so
    phi_rate <= margin a V / (g |d_y|) with a the least of the idle-thrust deceleration and the full-thrust
    acceleration (:func:`testbed.plan.preflight.slot_authority`) at the slots' speeds V (1 +- |d_y| / R), the path's
    flight-path angle and load factors 1 (braking) and 1 / cos(35 deg) (accelerating)."""
    if reach_y_m <= 0.0:
        return math.inf
    v = np.array([speed_mps * (1.0 - reach_y_m / radius_m), speed_mps * (1.0 + reach_y_m / radius_m)])
    gam = math.asin(max(-1.0, min(1.0, climb_mps / speed_mps)))
    brake, _ = slot_authority(nominal, thrust_max_n, v, gam, 1.0)
    _, accel = slot_authority(nominal, thrust_max_n, v, gam, 1.0 / math.cos(BANK_LIMIT_RAD))
    a = float(min(brake.min(), accel.min()))
    return max(0.0, ACCELERATION_MARGIN * a) * speed_mps / (G * reach_y_m)


def slot_spacing(collision_radius_m: float = 1.0) -> float:
    """The distance between neighbouring slots [m]: max(5 collision radii, span + 2 collision radii)."""
    span = load_airframe().span_m
    return max(SPACING_COLLISION_RADII * collision_radius_m, span + 2.0 * collision_radius_m)


def shape_slots(shape: str, n: int, spacing_m: float) -> np.ndarray:
    """Slots (n, 3) [m] [ahead, left, up] in the leader's frame, neighbours ``spacing_m`` apart, all behind it.

    * ``v``: pairs k = 1, 2, ... at (-k s, +-k s, 0), an odd last one on the axis one spacing behind the last pair;
    * ``diamond``: a square lattice of side ceil(sqrt(n)) turned 45 deg in the horizontal plane;
    * ``echelon``: (-k s, -k s, 0), k = 1..n (echelon right);
    * ``line_abreast``: (-s, (k - (n - 1) / 2) s, 0);
    * ``column``: (-k s, 0, 0);
    * ``box``: two levels s apart, each a grid of ceil(n / 2) slots in rows of two, s apart;
    * ``stacked``: (-s, 0, (k - (n - 1) / 2) s).
    """
    s = float(spacing_m)
    k = np.arange(n, dtype=float)
    if shape == "v":
        rank = np.floor(k / 2.0) + 1.0
        side = np.where(k % 2 == 0, 1.0, -1.0)
        pts = np.column_stack([-rank * s, side * rank * s, 0.0 * k])
        if n % 2 == 1:  # the last one on the V's axis, one spacing behind the last pair
            pts[-1] = [-(rank[-1]) * s - s, 0.0, 0.0]
        return pts
    if shape == "diamond":
        side_n = math.ceil(math.sqrt(n))
        i, j = np.divmod(np.arange(n), side_n)
        c = math.sqrt(0.5)  # the lattice (i, j) s turned 45 deg: its first point one spacing behind the leader
        return np.column_stack([-s - c * (i + j) * s, c * (i - j) * s, 0.0 * k])
    if shape == "echelon":
        return np.column_stack([-(k + 1) * s, -(k + 1) * s, 0.0 * k])
    if shape == "line_abreast":
        return np.column_stack([-s + 0.0 * k, (k - (n - 1) / 2.0) * s, 0.0 * k])
    if shape == "column":
        return np.column_stack([-(k + 1) * s, 0.0 * k, 0.0 * k])
    if shape == "box":
        level = np.where(k < math.ceil(n / 2), 0, 1)
        m = np.where(level == 0, k, k - math.ceil(n / 2))
        row, col = np.divmod(m, 2)
        return np.column_stack([-(row + 1) * s, (col - 0.5) * s, (level - 0.5) * s])
    if shape == "stacked":
        return np.column_stack([-s + 0.0 * k, 0.0 * k, (k - (n - 1) / 2.0) * s])
    raise ConfigError(f"shape = {shape!r}: must be one of {', '.join(SHAPES)}")


@dataclasses.dataclass(frozen=True)
class _PathDraw:
    """What a path kind draws (course, direction, turn angle, climb rate); the radius is applied by :meth:`spec`."""

    kind: str
    speed: float
    course: float
    left: bool
    angle: float
    climb: float

    @classmethod
    def draw(cls, rng: np.random.Generator, kind: str, speed: float) -> _PathDraw:
        course = float(rng.uniform(-math.pi, math.pi))
        left = bool(rng.random() < 0.5)
        low = math.pi / 3.0 if kind == "s_turn" else math.pi / 2.0
        high = math.pi / 2.0 if kind == "s_turn" else math.pi
        angle = float(rng.uniform(low, high))
        climb = 0.0
        if kind in ("climbing_turn", "descending_turn"):
            climb = float(rng.uniform(1.0, 2.0)) * (1.0 if kind == "climbing_turn" else -1.0)
        return cls(kind, speed, course, left, angle, climb)

    def spec(self, radius: float, bank_rate: float) -> tuple[LeaderPathSpec, float]:
        """The path at ``radius`` [m], rolling at ``bank_rate`` [rad/s], and its nominal duration [s] (its length
        over its speed, plus 5 s)."""
        speed, kind = self.speed, self.kind
        direction: Literal["left", "right"] = "left" if self.left else "right"
        other: Literal["left", "right"] = "right" if self.left else "left"
        roll = speed * (speed / radius) / (G * bank_rate)  # a roll-in's duration [s], centred on its join
        first_s = CONVERGE_BY_S + 0.5 * roll  # the first roll-in begins after the acceptance's 40 s (module doc)
        last_s = END_STRAIGHT_S + 0.5 * roll
        straight = SegmentSpec(kind="straight", duration_s=first_s)
        after = SegmentSpec(kind="straight", duration_s=last_s)
        segments: tuple[SegmentSpec, ...]
        if kind == "waypoints":  # two 90 deg corners; legs long enough for the fillets and their rolls
            legs = np.array(
                [radius + 150.0 + speed * first_s, 2.0 * radius + 150.0 + speed * roll, radius + 150.0 + speed * last_s]
            )
            side = 1.0 if self.left else -1.0
            local = np.array([[legs[0], 0.0], [legs[0], side * legs[1]], [legs[0] - legs[2], side * legs[1]]])
            c, s = math.cos(self.course), math.sin(self.course)
            world = local @ np.array([[c, s], [-s, c]])
            points = tuple((float(x), float(y)) for x, y in world)
            segments = (SegmentSpec(kind="waypoints", radius_m=radius, waypoints_m=points),)
            length = float(legs.sum())
        elif kind == "orbit":
            segments = (straight, SegmentSpec(kind="orbit", radius_m=radius, direction=direction, circles=1))
            length = first_s * speed + 2.0 * math.pi * radius
        elif kind == "s_turn":
            segments = (
                straight,
                SegmentSpec(kind="turn", radius_m=radius, angle_rad=self.angle, direction=direction),
                SegmentSpec(kind="turn", radius_m=radius, angle_rad=self.angle, direction=other),
                after,
            )
            length = (first_s + last_s) * speed + 2.0 * self.angle * radius
        else:
            turn = SegmentSpec(
                kind="turn", radius_m=radius, angle_rad=self.angle, direction=direction, climb_rate_mps=self.climb
            )
            segments = (straight, turn, after)
            length = (first_s + last_s) * speed + self.angle * radius
        spec = LeaderPathSpec(
            initial_position_m=(0.0, 0.0, 0.0),
            initial_course_rad=self.course,
            speed_mps=speed,
            segments=segments,
            limits=PathLimits(max_bank_rate_rad_s=bank_rate),
        )
        return spec, length / speed + 5.0


def _starts(rng: np.random.Generator, slots: np.ndarray, spacing: float, radius_m: float) -> np.ndarray | None:
    """Starts (n, 3) in the leader's frame: slots + a common offset + each one's jitter (module docstring); None
    when the draw's paths pass closer than two collision radii or a start is beyond 20 m of its slot."""
    n = slots.shape[0]
    common = np.array([-rng.uniform(4.0, 14.0), rng.uniform(-6.0, 6.0), rng.uniform(-3.0, 3.0)])
    starts = slots + common + rng.uniform(-1.0, 1.0, (n, 3)) * START_JITTER_FRACTION * spacing
    if np.any(np.linalg.norm(starts - slots, axis=1) > MAX_START_OFFSET_M):
        return None
    slot = assign_3d(starts, slots, "capt")
    if n > 1 and float(segment_distances_3d(starts, slots[slot]).min()) < 2.0 * radius_m:
        return None
    return starts


def generate_formation_3d(
    seed: int = 0,
    *,
    kind: str | None = None,
    shape: str | None = None,
    n: int | None = None,
    collision_radius_m: float = 1.0,
    origin_altitude_m: float = 400.0,
    name: str | None = None,
) -> Scenario:
    """A 3-D formation flight drawn from ``seed`` (module docstring): ``kind``, ``shape`` and ``n`` (3..16) are
    drawn when None.  Returns a resolved, validated scenario whose plan has no risky turn finding.

    Raises:
        ConfigError: an argument out of range, or no draw out of 50 fits (not seen in practice).
    """
    if kind is not None and kind not in PATH_KINDS:
        raise ConfigError(f"kind = {kind!r}: must be one of {', '.join(PATH_KINDS)}")
    if shape is not None and shape not in SHAPES:
        raise ConfigError(f"shape = {shape!r}: must be one of {', '.join(SHAPES)}")
    if n is not None and not (isinstance(n, int) and 3 <= n <= 16):
        raise ConfigError(f"n = {n!r}: must be an integer in 3..16")
    rng = np.random.default_rng(seed)
    spacing = slot_spacing(collision_radius_m)
    airframe = load_airframe()
    nominal = nominal_airframe(airframe, environment_at(origin_altitude_m))
    thrust_max = min(airframe.thrust_max_n, LimitsSpec().thrust_max_n)  # as plan_flight takes it
    for _ in range(_MAX_DRAWS):
        k = kind or str(rng.choice(PATH_KINDS))
        sh = shape or str(rng.choice(SHAPES))
        count = n or int(rng.integers(3, 17))
        speed = float(rng.uniform(22.0, 35.0))
        r_bank = speed * speed / (G * LEADER_BANK_FRACTION * math.tan(BANK_LIMIT_RAD))
        radius = float(rng.uniform(max(150.0, r_bank), 600.0))
        slots = shape_slots(sh, count, spacing)
        local = _starts(rng, slots, spacing, collision_radius_m)
        if local is None:
            continue
        path = _PathDraw.draw(rng, k, speed)
        c, s = math.cos(path.course), math.sin(path.course)
        jitter = course_jitter(speed, spacing, collision_radius_m)
        common = rng.uniform(-(MAX_COURSE_OFFSET_RAD - jitter), MAX_COURSE_OFFSET_RAD - jitter)
        course = path.course + common + rng.uniform(-jitter, jitter, count)
        starts = np.column_stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1], local[:, 2]])
        velocity = start_velocities(np.full(count, speed), course, np.zeros(count))
        if float(closest_approach(starts, velocity, start_horizon_s())[0].min()) < collision_radius_m:
            continue  # not seen with the derived jitter; the pre-flight start_crossing finding's test, kept exact
        followers = tuple(
            FollowerSpec(
                position_m=(float(p[0]), float(p[1]), float(p[2])),
                slot_m=(float(d[0]), float(d[1]), float(d[2])),
                airspeed_mps=speed,
                course_rad=float(q),
            )
            for p, d, q in zip(starts, slots, course)
        )
        label = name or f"generated3d_{k}_{sh}_n{count}_s{int(seed)}"
        reach = float(np.max(np.linalg.norm(slots[:, :2], axis=1)))
        reach_y = float(np.max(np.abs(slots[:, 1])))
        rate = min(PathLimits().max_bank_rate_rad_s, ROLL_SHARE * math.tan(BANK_LIMIT_RAD) * speed / reach)
        step = 1.0
        while radius <= 600.0:  # raised until the formation's widest slot flies the turn (module docstring)
            fit = acceleration_bank_rate(speed, radius, reach_y, path.climb, nominal, thrust_max)
            if fit <= 0.0:  # no roll is gentle enough (a descent at idle cannot brake): replace the draw
                break
            spec, duration = path.spec(radius, step * min(rate, fit))
            try:
                scenario = _scenario(label, seed, followers, spec, duration, collision_radius_m, origin_altitude_m)
                plan = plan_flight(scenario, scenario.name)
            except ConfigError:  # a segment too short for its (gentle) rolls: a wider turn is a longer one
                radius *= 1.1
                continue
            if not any(f.level == "risky" and f.code.startswith("turn") for f in plan.findings):
                return scenario
            radius, step = 1.1 * radius, 0.9 * step
    raise ConfigError(f"seed = {seed!r}: no 3-D formation out of {_MAX_DRAWS} draws fits (kind {kind}, shape {shape})")


def _scenario(
    name: str, seed: int, followers: Any, path: LeaderPathSpec, duration: float, radius_m: float, altitude: float
) -> Scenario:
    n = len(followers)
    scenario = Scenario(
        name=name,
        description=(
            f"generated by testbed.studies.formation_generator_3d.generate_formation_3d(seed={int(seed)}): "
            f"{n} followers, slots {slot_spacing(radius_m):g} m apart, starts within {MAX_START_OFFSET_M:g} m and "
            f"{math.degrees(MAX_COURSE_OFFSET_RAD):g} deg of their slots and the leader's course"
        ),
        followers=followers,
        seed=int(seed),
        duration_s=float(min(round(duration, 1), 600.0)),
        origin_altitude_m=float(altitude),
        leader=LeaderSpec(path=path),
        assignment="capt",
        graph=tree_graph(n, 3),
        collision_radius_m=float(radius_m),
    )
    validate(scenario, scenario.name)
    return scenario.resolved()
