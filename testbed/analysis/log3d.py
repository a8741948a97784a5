"""What the figures and the replays need of a 3-D log (docs/log-format.md, "A 3-D flight").

A log is **3-D** when it has the columns :data:`THREE_D_MARKERS` (``y`` and ``chi``); every other log takes the 2-D
code paths, unchanged.  Here: that test, the lateral limits the figures draw, and the pairwise separation in 3-D
(:func:`separation_3d`: the 2-D metrics of :mod:`testbed.analysis.metrics` measure in the x-z plane only).
Frames and signs are docs/three-d.md's: x forward, y LEFT, z up, course chi counter-clockwise from +x seen from
above, bank phi > 0 right wing down.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from controller.errors import ConfigError

__all__ = ["THREE_D_MARKERS", "LATERAL_LIMITS", "is_3d", "require_3d", "separation_3d"]

THREE_D_MARKERS = ("y", "chi")
"""A log with both columns is a 3-D flight's (the plant's lateral state: only a lateral plant logs them)."""

LATERAL_LIMITS: dict[str, float] = {"bank_max_rad": math.radians(35.0), "aileron_max_rad": 0.5}
"""Limits drawn on the 3-D figures [rad], symmetric: the bank command's clip,
``fdm_bridge.simplified_3d.DEFAULT_BANK_LIMIT_RAD`` = 35 deg (the leader path's ``max_bank_rad``; the JSBSim XML's
``fcs/bank-limit-rad`` 0.6109), and the aileron's, the XML's clip of ``fcs/aileron-cmd-rad`` (+-0.5 rad).  Kept
here as numbers, not imported, so that drawing a figure does not import the plants (the tests pin both to their
sources)."""


def is_3d(log: pd.DataFrame) -> bool:
    """The log is a 3-D flight's: it has :data:`THREE_D_MARKERS`."""
    return all(c in log.columns for c in THREE_D_MARKERS)


def require_3d(log: pd.DataFrame, columns: Sequence[str], needed_by: str, source: str = "log") -> None:
    """A 3-D log must have ``columns`` for ``needed_by``.

    Raises:
        ConfigError: one line naming the log, the missing columns and who needs them.
    """
    missing = [c for c in columns if c not in log.columns]
    if missing:
        raise ConfigError(
            f"{source}: a 3-D log (it has {', '.join(THREE_D_MARKERS)}) lacks column(s) {', '.join(missing)}; "
            f"{needed_by} needs {', '.join(columns)} (docs/log-format.md)"
        )


def separation_3d(
    ticks: np.ndarray, uavs: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray, radius_m: float
) -> tuple[list[dict], np.ndarray, np.ndarray, np.ndarray]:
    """Collisions, each pair's closest approach and the closest pair of every tick, from 3-D distances.

    Args:
        ticks: (T,) [s]; uavs: (n,) follower numbers; x, y, z: (T, n) [m] (NaN: no position, infinitely far);
        radius_m: the collision radius [m].

    Returns:
        (collisions, pair_min, tick_min, tick_pair): one {"pair": [i, j], "t_start_s", "t_end_s", "min_distance_m"} per
        maximal run of consecutive logged ticks with the pair closer than ``radius_m``, sorted by start time,
        then pair (as :func:`testbed.analysis.metrics.collision_intervals`); pair_min (P,) [m] the smallest
        distance of each pair over the flight, pairs in ``np.triu_indices(n, 1)`` order; tick_min (T,) [m] the smallest
        distance at each tick (inf where no pair is finite); tick_pair (T, 2) the 0-based columns (i < j) of
        that pair.  One pair at a time: memory O(T), time O(T n^2).
    """
    T, n = x.shape
    tick_min = np.full(T, np.inf)
    tick_pair = np.zeros((T, 2), dtype=np.intp)
    collisions: list[dict] = []
    pair_min = []
    for i in range(n - 1):
        for j in range(i + 1, n):
            d = np.sqrt((x[:, i] - x[:, j]) ** 2 + (y[:, i] - y[:, j]) ** 2 + (z[:, i] - z[:, j]) ** 2)
            d = np.where(np.isnan(d), np.inf, d)
            pair_min.append(float(d.min()) if T else np.inf)
            better = d < tick_min
            tick_min[better] = d[better]
            tick_pair[better] = (i, j)
            close = d < radius_m
            if not close.any():
                continue
            edges = np.diff(np.concatenate([[0], close.astype(np.int8), [0]]))
            for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
                collisions.append(
                    {
                        "pair": [int(uavs[i]), int(uavs[j])],
                        "t_start_s": float(ticks[a]),
                        "t_end_s": float(ticks[b - 1]),
                        "min_distance_m": float(d[a:b].min()),
                    }
                )
    collisions.sort(key=lambda c: (c["t_start_s"], c["pair"]))
    return collisions, np.array(pair_min, dtype=float), tick_min, tick_pair
