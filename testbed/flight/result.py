"""What one flight returns: :class:`FlightResult`, with its plan, its log, a typed summary and how it ended.

``formation run`` writes exactly what a :class:`FlightResult` holds: ``log.csv`` is :attr:`FlightResult.log`,
``summary.json`` is :meth:`FlightResult.to_json`, ``plots/`` is :meth:`FlightResult.plot`.  The notebook path
(load, fly both plants, compare, plot) is docs/api.md.
"""

from __future__ import annotations

import enum
import json
import math
import signal
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypedDict

import pandas as pd

from testbed.analysis.segments import ThreeDSummary
from testbed.files.writing import json_safe
from testbed.plan.flight_plan import FlightPlan

__all__ = [
    "Status",
    "Divergence",
    "Collision",
    "FollowerSummary",
    "FlightSummary",
    "LoopTiming",
    "FlightResult",
]


class Status(enum.Enum):
    """How a flight ended, and the exit code ``formation run`` gives for it."""

    COMPLETED = "completed"
    """Flew to the end (exit 0)."""
    DIVERGED = "diverged"
    """Left its envelope: NaN, stall, too slow or fast, too steep, ground contact (exit 1)."""
    INTERRUPTED = "interrupted"
    """Stopped by SIGINT (Ctrl-C, exit 130) or SIGTERM (exit 143) at a tick boundary."""


@dataclass(frozen=True)
class Divergence:
    """Where a flight left its envelope: the time [s] and which followers broke which limit."""

    time_s: float
    reason: str

    def as_dict(self) -> dict[str, Any]:
        return {"time_s": self.time_s, "reason": self.reason}


@dataclass(frozen=True)
class Collision:
    """One maximal run of logged ticks in which a pair is closer than the collision radius."""

    pair: tuple[int, int]  #: 1-based uav numbers, i < j
    t_start_s: float
    t_end_s: float
    min_distance_m: float


@dataclass(frozen=True)
class FollowerSummary:
    """One follower's figures (``summary.json``'s ``per_follower``)."""

    uav: int
    slot: int | None
    final_error_m: float | None
    convergence_time_s: float | None
    min_separation_m: float | None


def _optional_float(value: Any) -> float | None:
    return None if value is None else float(value)


@dataclass(frozen=True)
class FlightSummary(Mapping[str, Any]):
    """The summary of one flight, typed; the units are in the field names.

    Also a read-only mapping of ``summary.json``'s keys (``summary["min_separation_m"]``), in the file's order:
    :meth:`as_dict` is the mapping as written, every key (the optional blocks, such as ``conditions``, too).
    Field meanings: :func:`testbed.analysis.metrics.summarize` and docs/log-format.md.
    """

    scenario: str
    seed: int
    plant: str
    duration_s: float
    n_followers: int
    collision_radius_m: float
    min_separation_m: float | None
    min_separation_pair: tuple[int, int] | None
    min_separation_time_s: float | None
    collisions: tuple[Collision, ...]
    convergence_time_s: float | None
    final_position_error_m: float | None
    thrust_min_n: float | None
    thrust_max_n: float | None
    elevator_min_rad: float | None
    elevator_max_rad: float | None
    ppc_violation: bool | None  #: None: the law has no prescribed-performance envelope (a per-tick law)
    region_violation: bool
    diverged: bool
    wall_time_s: float
    thrust_peak_time_s: float | None
    region_excess_max_m: float | None
    ppc_margin_min: float | None
    per_follower: tuple[FollowerSummary, ...]
    divergence: Divergence | None
    interrupted: bool
    signal: str | None
    conditions: Mapping[str, Any] | None
    _mapping: Mapping[str, Any] = field(repr=False, compare=False)
    three_d: ThreeDSummary | None = None
    """3-D flights only (``summary.json``'s ``three_d``, :mod:`testbed.analysis.segments`); None (and no key) in 2-D."""

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FlightSummary:
        """The typed view of a summary mapping (what :func:`~testbed.analysis.metrics.summarize` and the run give)."""
        pair = data.get("min_separation_pair")
        div = data.get("divergence")
        return cls(
            scenario=str(data.get("scenario", "")),
            seed=int(data.get("seed", 0)),
            plant=str(data["plant"]),
            duration_s=float(data["duration_s"]),
            n_followers=int(data["n_followers"]),
            collision_radius_m=float(data["collision_radius_m"]),
            min_separation_m=_optional_float(data["min_separation_m"]),
            min_separation_pair=None if pair is None else (int(pair[0]), int(pair[1])),
            min_separation_time_s=_optional_float(data["min_separation_time_s"]),
            collisions=tuple(
                Collision(
                    (int(c["pair"][0]), int(c["pair"][1])),
                    float(c["t_start_s"]),
                    float(c["t_end_s"]),
                    float(c["min_distance_m"]),
                )
                for c in data["collisions"]
            ),
            convergence_time_s=_optional_float(data["convergence_time_s"]),
            final_position_error_m=_optional_float(data["final_position_error_m"]),
            thrust_min_n=_optional_float(data["thrust_min_n"]),
            thrust_max_n=_optional_float(data["thrust_max_n"]),
            elevator_min_rad=_optional_float(data["elevator_min_rad"]),
            elevator_max_rad=_optional_float(data["elevator_max_rad"]),
            ppc_violation=None if data["ppc_violation"] is None else bool(data["ppc_violation"]),
            region_violation=bool(data["region_violation"]),
            diverged=bool(data["diverged"]),
            wall_time_s=float(data["wall_time_s"]),
            thrust_peak_time_s=_optional_float(data["thrust_peak_time_s"]),
            region_excess_max_m=_optional_float(data["region_excess_max_m"]),
            ppc_margin_min=_optional_float(data["ppc_margin_min"]),
            per_follower=tuple(
                FollowerSummary(
                    int(f["uav"]),
                    None if f.get("slot") is None else int(f["slot"]),
                    _optional_float(f["final_error_m"]),
                    _optional_float(f["convergence_time_s"]),
                    _optional_float(f["min_separation_m"]),
                )
                for f in data["per_follower"]
            ),
            divergence=None if div is None else Divergence(float(div["time_s"]), str(div["reason"])),
            interrupted=bool(data.get("interrupted", False)),
            signal=data.get("signal"),
            conditions=data.get("conditions"),
            _mapping=dict(data),
            three_d=None if data.get("three_d") is None else ThreeDSummary.from_dict(data["three_d"]),
        )

    def as_dict(self) -> dict[str, Any]:
        """The summary as ``summary.json`` holds it (without the run's ``preflight`` and ``files``)."""
        return dict(self._mapping)

    def __getitem__(self, key: str) -> Any:
        return self._mapping[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._mapping)

    def __len__(self) -> int:
        return len(self._mapping)

    @property
    def collided(self) -> bool:
        """Two followers came closer than the collision radius."""
        return bool(self.collisions)

    @property
    def converged(self) -> bool:
        """Every follower stayed within the convergence threshold from some time to the end."""
        return self.convergence_time_s is not None and math.isfinite(self.convergence_time_s)


class LoopTiming(TypedDict, total=False):
    """Wall time [s] of a flight by phase, and its number of control ticks."""

    plant_s: float
    bridge_s: float
    controller_s: float
    logging_s: float
    loop_s: float
    ticks: int
    fused: bool
    workers: int


@dataclass
class FlightResult:
    """One flight: its plan, its log, its typed summary, and how it ended.

    Attributes:
        plan: the flight plan it flew (resolved scenario, formation, pre-flight findings).
        plant: the plant's registered name.
        log: one row per follower per logged tick (docs/log-format.md).
        summary: the typed summary (also a mapping of ``summary.json``'s keys).
        status: completed, diverged or interrupted.
        message: one line: what it flew, or when and why it stopped.
        divergence: where it left its envelope, or None.
        signal: the signal that stopped it (SIGINT, SIGTERM), or None.
        out_dir: the folder it wrote into, or None (a temporary folder, removed).
        timing: wall time by phase.
    """

    plan: FlightPlan
    plant: str
    log: pd.DataFrame
    summary: FlightSummary
    status: Status
    message: str
    divergence: Divergence | None = None
    signal: int | None = None
    out_dir: Path | None = None
    timing: LoopTiming = field(default_factory=lambda: LoopTiming())

    @property
    def success(self) -> bool:
        """Flew to the end."""
        return self.status is Status.COMPLETED

    @property
    def interrupted(self) -> int | None:
        """The signal that stopped the flight, or None (the same as :attr:`signal`)."""
        return self.signal

    @property
    def exit_code(self) -> int:
        """``formation run``'s exit code for this flight: 0 completed, 1 diverged, 128 + the signal's number."""
        if self.status is Status.INTERRUPTED and self.signal is not None:
            return 128 + int(signal.Signals(self.signal))
        return 1 if self.status is Status.DIVERGED else 0

    @property
    def formation(self) -> dict[str, Any]:
        """The planned formation as plain lists (:meth:`FlightPlan.formation_info`)."""
        return self.plan.formation_info()

    def to_json(self) -> str:
        """``summary.json``'s text for this flight (its ``files`` list aside): the summary and the findings."""
        data = {**self.summary.as_dict(), "preflight": [f.as_dict() for f in self.plan.findings]}
        return json.dumps(json_safe(data), indent=2, allow_nan=False)  # NaN as null, as summary.json has it

    def plot(self, out_dir: str | Path) -> list[Path]:
        """Draw the run's figures (as ``formation run`` does into ``plots/``) into ``out_dir``; their paths."""
        from testbed.analysis.plots import make_plots

        s = self.plan.scenario
        return make_plots(
            self.log,
            Path(out_dir),
            title=f"{s.name} on {self.plant}",
            collision_radius_m=s.collision_radius_m,
            limits={
                "thrust_min_n": s.limits.thrust_min_n,
                "thrust_max_n": s.limits.thrust_max_n,
                "elevator_max_rad": s.limits.elevator_max_rad,
            },
        )
