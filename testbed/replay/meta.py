"""What a replay of a log needs besides the log: the scenario's origin, names and radii (``docs/replay.md``).

Both replays (:mod:`testbed.replay.acmi`, :mod:`testbed.replay.animation`) read the log and then this: from the
scenario file
the user names, else from the ``scenario.resolved.yaml`` that ``formation run`` writes beside every log, else the
documented defaults (a log copied away from its run), in that order; :attr:`ReplayMeta.source` says which.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from controller.errors import ConfigError
from testbed.scenario.geodesy import GeoOrigin

__all__ = ["RESOLVED_NAME", "ReplayMeta", "replay_meta", "check_uav_column", "check_followers"]

RESOLVED_NAME = "scenario.resolved.yaml"


@dataclass(frozen=True)
class ReplayMeta:
    """The scenario's part of a replay.

    Attributes:
        title: the scenario's name ("" when no scenario was found).
        names: follower names, ``names[u - 1]`` for follower number u; () = ``uav<u>``.
        origin: where the frame lies on the Earth.
        origin_altitude_m: altitude of z = 0 [m above sea level].
        collision_radius_m: two followers closer than this collide [m].
        convergence_threshold_m: a follower this close to its slot has converged [m].
        source: where these came from, for the user (a path, or ``"defaults"``).
    """

    title: str = ""
    names: tuple[str, ...] = ()
    origin: GeoOrigin = field(default_factory=GeoOrigin)
    origin_altitude_m: float = 300.0
    collision_radius_m: float = 1.0
    convergence_threshold_m: float = 0.5
    source: str = "defaults"

    @classmethod
    def from_scenario(cls, scenario, source: str) -> ReplayMeta:
        """The replay's part of a loaded :class:`~testbed.scenario.spec.Scenario`."""
        return cls(
            title=scenario.name,
            names=scenario.names,
            origin=scenario.origin,
            origin_altitude_m=scenario.origin_altitude_m,
            collision_radius_m=scenario.collision_radius_m,
            convergence_threshold_m=scenario.convergence_threshold_m,
            source=source,
        )

    def name(self, uav: int) -> str:
        """The name of follower number ``uav`` (1-based)."""
        return self.names[uav - 1] if 1 <= uav <= len(self.names) else f"uav{uav}"


def replay_meta(log_path: Path, scenario_path: Path | None = None) -> ReplayMeta:
    """The scenario of the log at ``log_path``: ``scenario_path`` if given, else ``scenario.resolved.yaml``
    beside the log, else the defaults.

    The scenario's ``controller`` block is not read: a replay needs none of it, and a log flown by a position law
    of one's own replays where that law is not registered.

    Raises:
        ConfigError: the scenario file cannot be read or is not a valid scenario (one line, exit 2).
    """
    from collections.abc import Mapping

    from testbed.files.reading import read_yaml_file
    from testbed.scenario.loading import load_scenario

    path = scenario_path if scenario_path is not None else Path(log_path).parent / RESOLVED_NAME
    if scenario_path is None and not path.exists():
        return ReplayMeta()
    data = read_yaml_file(path, "scenario file")
    if isinstance(data, Mapping):
        data = {k: v for k, v in data.items() if k != "controller"}
    return ReplayMeta.from_scenario(load_scenario(data, source=str(path), folder=path.parent), str(path))


def check_uav_column(uavs: np.ndarray, log_path: Path) -> None:
    """The log's ``uav`` column must hold follower numbers: integers in 1 .. the most followers a scenario may have
    (:data:`testbed.scenario.spec.MAX_FOLLOWERS`).  Before, 0, -3, 1.5 or NaN were taken (NaN as no follower at
    all, 1.5 as follower 1, a negative one as a negative Tacview id).

    Raises:
        ConfigError: one line naming the log, the column, the first bad value and its row.
    """
    from testbed.scenario.spec import MAX_FOLLOWERS

    u = np.asarray(uavs, dtype=float)
    with np.errstate(invalid="ignore"):
        bad = ~(np.isfinite(u) & (u == np.round(u)) & (u >= 1) & (u <= MAX_FOLLOWERS))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ConfigError(
            f"log = {str(log_path)!r}: column uav = {u[k]:g} (data row {k + 1}): must be a follower number, an "
            f"integer in 1 .. {MAX_FOLLOWERS}"
        )


def check_followers(uavs: np.ndarray, meta: ReplayMeta, log_path: Path) -> None:
    """The log's follower numbers must be the scenario's, 1 .. n, when a scenario was found.

    Raises:
        ConfigError: the log has a follower the scenario does not.
    """
    numbers = np.unique(np.asarray(uavs))
    if meta.names and not np.array_equal(numbers, np.arange(1, len(meta.names) + 1)):
        raise ConfigError(
            f"log = {str(log_path)!r}: has {len(numbers)} followers ({int(numbers[0])} .. {int(numbers[-1])}), but "
            f"the scenario {meta.source!r} has {len(meta.names)}: name the log's own scenario with --scenario"
        )
