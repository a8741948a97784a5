"""Winds that do not vary in space: a steady wind and a 1-cos gust, with their rates.

Both are functions of time only, so every follower feels the same value at the same time, on both plants.
The gust (the "1-cos" discrete gust of MIL-F-8785C and MIL-HDBK-1797, with a hold between its rise and
fall, as simulators commonly model it):

    s(t) = 0                                    t < t0
           (1 - cos(pi (t - t0) / T_r)) / 2      t0 <= t < t0 + T_r                    (rise)
           1                                    t0 + T_r <= t < t0 + T_r + T_h        (hold)
           (1 + cos(pi (t - t1) / T_f)) / 2      t1 = t0 + T_r + T_h <= t < t1 + T_f   (fall)
           0                                    after

and the gust's wind is A s(t) (cos(theta), sin(theta)) in the inertial (x forward, z up) frame: theta = 0 a
tailwind along +x, pi a headwind, pi / 2 an updraft.  Its rate s'(t) is continuous (the profile is C1), so
the simplified plant's wind-rate terms stay bounded.  :mod:`testbed.conditions.flight_conditions` flies them on both
plants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Gust", "gust_profile", "wind_at"]


@dataclass(frozen=True)
class Gust:
    """A 1-cos gust: start [s], rise, hold and fall times [s], amplitude [m/s] and direction [rad]."""

    start_s: float
    rise_s: float
    hold_s: float
    fall_s: float
    amplitude_mps: float
    direction_rad: float = math.pi  # a headwind

    def __post_init__(self) -> None:
        for name in ("start_s", "hold_s"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0.0):
                raise ValueError(f"{name} = {getattr(self, name)!r}: must be >= 0 s")
        for name in ("rise_s", "fall_s"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0.0):
                raise ValueError(f"{name} = {getattr(self, name)!r}: must be > 0 s")
        if not (math.isfinite(self.amplitude_mps) and math.isfinite(self.direction_rad)):
            raise ValueError("amplitude_mps and direction_rad must be finite")


def gust_profile(t_s: np.ndarray | float, gust: Gust) -> tuple[np.ndarray, np.ndarray]:
    """(s(t), s'(t) [1/s]) of the gust's profile (module docstring), shapes of ``t_s``."""
    t = np.asarray(t_s, dtype=float)
    t0, tr, th, tf = gust.start_s, gust.rise_s, gust.hold_s, gust.fall_s
    t1 = t0 + tr + th
    rise = (t >= t0) & (t < t0 + tr)
    hold = (t >= t0 + tr) & (t < t1)
    fall = (t >= t1) & (t < t1 + tf)
    s = np.where(rise, 0.5 * (1.0 - np.cos(math.pi * (t - t0) / tr)), 0.0)
    s = np.where(hold, 1.0, s)
    s = np.where(fall, 0.5 * (1.0 + np.cos(math.pi * (t - t1) / tf)), s)
    rate = np.where(rise, 0.5 * math.pi / tr * np.sin(math.pi * (t - t0) / tr), 0.0)
    rate = np.where(fall, -0.5 * math.pi / tf * np.sin(math.pi * (t - t1) / tf), rate)
    return s, rate


def wind_at(
    t_s: np.ndarray | float, steady_mps: tuple[float, float] = (0.0, 0.0), gust: Gust | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(W, W') at the times ``t_s``: the wind [m/s] and its rate [m/s^2], each shape ``(*t.shape, 2)`` in
    (x, z), of a steady wind plus an optional gust."""
    t = np.asarray(t_s, dtype=float)
    w = np.broadcast_to(np.asarray(steady_mps, dtype=float), (*t.shape, 2)).copy()
    rate = np.zeros((*t.shape, 2))
    if gust is not None:
        s, ds = gust_profile(t, gust)
        direction = np.array([math.cos(gust.direction_rad), math.sin(gust.direction_rad)])
        w += gust.amplitude_mps * s[..., None] * direction
        rate += gust.amplitude_mps * ds[..., None] * direction
    return w, rate
