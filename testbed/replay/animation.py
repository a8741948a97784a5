"""The formation as a film (``formation animate``, ``docs/replay.md``): a matplotlib animation of a log.

Each video frame shows the latest logged tick at or before its flight time (``speed`` flight seconds per video
second, :data:`FPS` frames per second; no interpolation, so what is drawn is what was logged):

* every follower (a dot in its colour) with its trail, the path flown so far;
* the collision-avoidance regions Omega_ib and the slots, drawn by the same functions as ``trajectories.png``
  (:func:`testbed.analysis.plots.region_collection`, :func:`testbed.analysis.plots.draw_slots`), and the virtual leader;
* the separations: a segment for every pair (up to 10 followers; beyond, each follower to its nearest
  neighbour), red closer than the collision radius, orange closer than twice it, grey otherwise;
* a clock and the worst separation so far (red once it is below the collision radius).

``frame="leader"``: positions relative to the virtual leader (the leader-fixed frame, where slots and regions
stand still).  ``frame="inertial"``: the paper's inertial frame, the view moving with the leader (the same
window as the leader frame's, so the scale does not change) and the trails the paths over the ground.

A 3-D log (:func:`testbed.analysis.log3d.is_3d`: it has ``y`` and ``chi``) is drawn as a **top view**, seen from
above with y to the left of x (docs/three-d.md): ``frame="leader"`` in the leader's frame that turns with its
course chi_L (ahead of the leader, to its left: :func:`testbed.analysis.plots.leader_frame`), where the slots
(slot_x, slot_y) stand still; ``frame="inertial"`` over the ground (x, y), the slots where they truly are, p - e,
turning with the leader, in a window that holds the formation whatever the leader's course.  The regions
Omega_ib live in the x-z plane and are not drawn; separations and the worst one are 3-D distances.

The figure's artists are made once and updated in place (``set_offsets``, ``set_data``, ``set_segments``), which
is what makes a matplotlib animation fast.  MP4 goes through matplotlib's FFMpegWriter with the ffmpeg binary that
imageio-ffmpeg ships; GIF through Pillow (matplotlib's own dependency), also the fallback when no ffmpeg runs.
"""

from __future__ import annotations

import contextlib
import errno
import math
import signal
import subprocess
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from controller.errors import ConfigError
from testbed.analysis.log3d import is_3d, require_3d, separation_3d
from testbed.analysis.metrics import first_finite, log_grid, region_outline, separation_minima
from testbed.analysis.plots import TOP_VIEW_NOTE, draw_slots, follower_colors, leader_frame, region_collection
from testbed.replay.meta import ReplayMeta

__all__ = [
    "ANIMATE_COLUMNS",
    "ANIMATE_COLUMNS_3D",
    "ANIMATION_FILE",
    "FPS",
    "DPI_RANGE",
    "FRAMES",
    "MAX_FRAMES",
    "SPEED_RANGE",
    "FormationAnimation",
    "build_animation",
    "deferred_interrupts",
    "frame_count",
    "save_animation",
]

ANIMATE_COLUMNS = ("t", "uav", "x", "z", "leader_x", "leader_z", "slot_x", "slot_z", "b_x", "b_z", "c")
"""The log columns the animation needs (docs/log-format.md)."""
ANIMATE_COLUMNS_3D = ("y", "chi", "leader_y", "leader_chi", "slot_y", "e_x", "e_y")
"""What a 3-D log needs besides :data:`ANIMATE_COLUMNS` (its top view)."""
ANIMATION_FILE = "animation.mp4"
"""``formation animate``'s default output, beside the log."""
FPS = 25
"""Video frames per second (a GIF counts its frame delay in 1/100 s: 4 of them, exactly)."""
FRAMES = ("leader", "inertial")
SPEED_RANGE = (0.1, 100.0)
"""Flight seconds per video second allowed (a 60 s flight: 10 min of video to 0.6 s)."""
MAX_FRAMES = 1_000_000
"""Most video frames a film may have: 11 hours at :data:`FPS`, the longest flight a scenario allows (3,600 s) at
the slowest speed (0.1x) with room to spare.  A log whose time span needs more at the ``--speed`` given is refused
before anything is allocated (a log with a 1e9 s gap once asked for a 1.8 TiB frame index)."""
DPI_RANGE = (10.0, 600.0)
"""Pixels per inch of the figure allowed (``formation animate --dpi``; 960 x 540 pixels at the default 100)."""
_PAIRS_ALL = 10  # up to this many followers a segment for every pair, beyond it the nearest neighbour only
_MARGIN = 0.08  # of the window's size, around everything the leader frame shows
_GREY, _ORANGE, _RED = (0.6, 0.6, 0.6, 0.6), (1.0, 0.55, 0.0, 0.9), (0.85, 0.0, 0.0, 1.0)


@dataclass
class FormationAnimation:
    """A figure of one log and how to put it at any logged tick.

    Attributes:
        fig: the figure (no pyplot: :class:`matplotlib.figure.Figure`).
        ticks: (T,) the logged times [s].
        frame_ticks: (F,) the tick index each video frame shows.
        speed: flight seconds per video second; fps: video frames per second.
        frame: ``"leader"`` or ``"inertial"``.
        uavs: (n,) follower numbers, in the column order of every (T, n) array and artist.
        followers: the dots (a PathCollection: its offsets are the n positions drawn, (n, 2) [m]).
        trails: one Line2D per follower (the path up to the tick drawn).
        regions, slots, leader, links, clock, worst: the other artists (module docstring).
    """

    fig: Figure
    ticks: np.ndarray
    frame_ticks: np.ndarray
    speed: float
    fps: int
    frame: str
    uavs: np.ndarray
    followers: object
    trails: list
    regions: object
    slots: object
    leader: object
    links: LineCollection
    clock: object
    worst: object
    _x: np.ndarray  # (T, n) drawn x [m], in the animation's frame
    _z: np.ndarray
    _lx: np.ndarray  # (T,) leader in the drawn frame (0 in the leader frame)
    _lz: np.ndarray
    _outlines: list  # each follower's region outline relative to the leader, (m, 2)
    _slot_rel: np.ndarray  # (n, 2) slots relative to the leader
    _pairs: np.ndarray | None  # (P, 2) column pairs drawn; None: nearest neighbours
    _window: tuple[float, float, float, float]  # x0, x1, z0, z1 relative to the leader
    _worst: np.ndarray  # (T,) worst separation up to each tick [m]
    _worst_at: np.ndarray  # (T,) the tick index where it happened
    _worst_pair: np.ndarray  # (T, 2) its pair's follower numbers
    _radius: float
    _slot_track: np.ndarray | None = None  # 3-D inertial: (T, n, 2) the true slots drawn at each tick
    _depth: np.ndarray | None = None  # 3-D: (T, n) the coordinate not drawn (z), for 3-D distances

    @property
    def n_frames(self) -> int:
        """The number of video frames, F."""
        return len(self.frame_ticks)

    def tick_at(self, t: float) -> int:
        """The index of the latest logged tick at or before flight time ``t`` [s] (the first tick before it)."""
        return max(0, int(np.searchsorted(self.ticks, t + 1e-9 * max(1.0, abs(t)), side="right")) - 1)

    def update(self, k: int) -> tuple:
        """Video frame ``k``: draw its tick; the artists changed (FuncAnimation's ``func``)."""
        return self.show(int(self.frame_ticks[k]))

    def show(self, tick: int) -> tuple:
        """Put every artist at logged tick index ``tick``; the artists changed."""
        x, z = self._x[tick], self._z[tick]
        lx, lz = float(self._lx[tick]), float(self._lz[tick])
        self.followers.set_offsets(np.column_stack([x, z]))  # type: ignore[attr-defined]
        for j, line in enumerate(self.trails):
            line.set_data(self._x[: tick + 1, j], self._z[: tick + 1, j])
        if self.frame == "inertial":
            shift = np.array([lx, lz])
            self.regions.set_verts([o + shift for o in self._outlines])  # type: ignore[attr-defined]
            if self._slot_track is not None:
                self.slots.set_offsets(self._slot_track[tick])  # type: ignore[attr-defined]
            else:
                self.slots.set_offsets(self._slot_rel + shift)  # type: ignore[attr-defined]
            self.leader.set_data([lx], [lz])  # type: ignore[attr-defined]
            x0, x1, z0, z1 = self._window
            self.fig.axes[0].set_xlim(lx + x0, lx + x1)
            self.fig.axes[0].set_ylim(lz + z0, lz + z1)
        segments, colors = self._links_at(x, z, None if self._depth is None else self._depth[tick])
        self.links.set_segments(segments)
        self.links.set_colors(colors)
        t = float(self.ticks[tick])
        self.clock.set_text(f"t = {t:6.2f} s   ({self.speed:g}x)")  # type: ignore[attr-defined]
        d = float(self._worst[tick])
        if math.isfinite(d):
            i, j = self._worst_pair[tick]
            when = float(self.ticks[self._worst_at[tick]])
            self.worst.set_text(  # type: ignore[attr-defined]
                f"worst separation so far {d:.2f} m (UAV {i}-{j}, t = {when:.2f} s); "
                f"collision radius {self._radius:g} m"
            )
            self.worst.set_color(_RED if d < self._radius else "0.15")  # type: ignore[attr-defined]
        return (self.followers, *self.trails, self.regions, self.slots, self.leader, self.links, self.clock, self.worst)

    def _links_at(self, x: np.ndarray, z: np.ndarray, depth: np.ndarray | None = None) -> tuple[list, list]:
        """The separation segments at positions x, z ((n,) [m], drawn frame) and their colours (module docstring);
        ``depth`` (n,) [m], a 3-D log's coordinate not drawn, counts in the distances."""
        n = len(x)
        if n < 2:
            return [], []
        if self._pairs is not None:
            pairs = self._pairs
        else:  # each follower to its nearest neighbour (each pair once)
            d2 = (x[:, None] - x[None, :]) ** 2 + (z[:, None] - z[None, :]) ** 2
            if depth is not None:
                d2 = d2 + (depth[:, None] - depth[None, :]) ** 2
            np.fill_diagonal(d2, np.inf)
            d2[~np.isfinite(d2)] = np.inf
            nearest = np.argmin(d2, axis=1)
            pairs = np.unique(np.sort(np.column_stack([np.arange(n), nearest]), axis=1), axis=0)
        i, j = pairs[:, 0], pairs[:, 1]
        if depth is None:
            d = np.hypot(x[i] - x[j], z[i] - z[j])
        else:
            d = np.sqrt((x[i] - x[j]) ** 2 + (z[i] - z[j]) ** 2 + (depth[i] - depth[j]) ** 2)
        ok = np.isfinite(d)
        segments = [((x[a], z[a]), (x[b], z[b])) for a, b in zip(i[ok], j[ok])]
        colors = [_RED if v < self._radius else _ORANGE if v < 2 * self._radius else _GREY for v in d[ok]]
        return segments, colors


def _window(rel_x: np.ndarray, rel_z: np.ndarray, outlines: list, slots: np.ndarray, aspect: float) -> tuple:
    """x0, x1, z0, z1 relative to the leader: everything the leader frame shows, with a margin, widened to the
    axes' aspect ratio (equal scales on x and z)."""
    xs = [rel_x[np.isfinite(rel_x)], slots[:, 0], [0.0]] + [o[:, 0] for o in outlines]
    zs = [rel_z[np.isfinite(rel_z)], slots[:, 1], [0.0]] + [o[:, 1] for o in outlines]
    x_all, z_all = np.concatenate(xs), np.concatenate(zs)
    x0, x1, z0, z1 = float(x_all.min()), float(x_all.max()), float(z_all.min()), float(z_all.max())
    w, h = max(x1 - x0, 1.0), max(z1 - z0, 1.0)
    w, h = w * (1 + 2 * _MARGIN), h * (1 + 2 * _MARGIN)
    if w / h < aspect:
        w = h * aspect
    else:
        h = w / aspect
    cx, cz = (x0 + x1) / 2, (z0 + z1) / 2
    return cx - w / 2, cx + w / 2, cz - h / 2, cz + h / 2


def frame_count(span_s: float, speed: float, fps: int = FPS, source: str = "log") -> int:
    """The video frames of a log spanning ``span_s`` [s] at ``speed`` flight seconds per video second:
    floor(fps span / speed) + 1.

    Raises:
        ConfigError: more than :data:`MAX_FRAMES` (the line names ``source``, the log, and ``--speed``).
    """
    frames = math.floor(span_s * fps / speed + 1e-9) + 1
    if frames <= MAX_FRAMES:
        return int(frames)
    need = span_s * fps / (MAX_FRAMES - 1)
    how = (
        f"give --speed >= {math.ceil(need * 10) / 10:g}"
        if need <= SPEED_RANGE[1]
        else f"no --speed up to {SPEED_RANGE[1]:g} fits it: cut the log"
    )
    raise ConfigError(
        f"{source}: spans {span_s:g} s of flight, which at --speed {speed:g} would be {frames:,} video frames at "
        f"{fps} fps; at most {MAX_FRAMES:,} are allowed: {how}"
    )


def build_animation(
    log: pd.DataFrame,
    meta: ReplayMeta,
    *,
    frame: str = "leader",
    speed: float = 10.0,
    fps: int = FPS,
    size_in: tuple[float, float] = (9.6, 5.4),
    still: bool = False,
    source: str = "log",
) -> FormationAnimation:
    """The animation of ``log`` (docs/log-format.md; needs :data:`ANIMATE_COLUMNS`), drawn at its first tick.

    Args:
        log: the tidy log.
        meta: names, the collision radius and the title (:func:`testbed.replay.meta.replay_meta`).
        frame: ``"leader"`` or ``"inertial"`` (module docstring).
        speed: flight seconds per video second, in :data:`SPEED_RANGE`.
        fps: video frames per second.
        size_in: figure size [in] (the pixels are this times the dpi given to :func:`save_animation`).
        still: only one picture will be drawn (:meth:`FormationAnimation.show`): no video frames are indexed.
        source: how the log is named in a refusal (``log = '<path>'``).

    Raises:
        ConfigError: an empty log, non-finite t, or two rows for one (t, uav)
        (:func:`testbed.analysis.metrics.log_grid`); a film of more than :data:`MAX_FRAMES` frames.
        ValueError: ``frame`` or ``speed`` outside what is allowed (the command line checks both first).
    """
    if frame not in FRAMES:
        raise ValueError(f"frame = {frame!r}: must be one of {', '.join(FRAMES)}")
    if not SPEED_RANGE[0] <= speed <= SPEED_RANGE[1]:
        raise ValueError(f"speed = {speed!r}: must be in [{SPEED_RANGE[0]:g}, {SPEED_RANGE[1]:g}]")
    three_d = is_3d(log)
    if three_d:
        require_3d(log, ANIMATE_COLUMNS_3D, "the 3-D animation", source)
    columns = ANIMATE_COLUMNS + (ANIMATE_COLUMNS_3D if three_d else ())
    ticks, uavs, g = log_grid(log, tuple(c for c in columns if c not in ("t", "uav")))
    count = 1 if still else frame_count(float(ticks[-1] - ticks[0]), speed, fps, source)
    T, n = g["x"].shape
    colors = follower_colors(n)
    lx = first_finite(g["leader_x"], axis=1)  # every row of a tick carries the same leader
    lz = first_finite(g["leader_z"], axis=1)
    slot_track = depth = None
    if three_d:  # the top view: "z" below is the drawn vertical axis, y (module docstring)
        ly, lchi = first_finite(g["leader_y"], axis=1), first_finite(g["leader_chi"], axis=1)
        rel_x, rel_z = leader_frame(g["x"] - lx[:, None], g["y"] - ly[:, None], lchi[:, None])
        slot_rel = np.column_stack([first_finite(g[k], axis=0) for k in ("slot_x", "slot_y")])
        outlines: list = []
        depth = g["z"]
        if frame == "leader":
            x, z, llx, llz = rel_x, rel_z, np.zeros(T), np.zeros(T)
        else:
            x, z, llx, llz = g["x"], g["y"], lx, ly
            slot_track = np.stack([g["x"] - g["e_x"], g["y"] - g["e_y"]], axis=-1)
    else:
        rel_x, rel_z = g["x"] - lx[:, None], g["z"] - lz[:, None]
        # each follower's slot and region (constant through a flight), taken at its first logged tick
        slot_x, slot_z, b_x, b_z, c = (first_finite(g[k], axis=0) for k in ("slot_x", "slot_z", "b_x", "b_z", "c"))
        slot_rel = np.column_stack([slot_x, slot_z])
        outlines = [region_outline(float(b_x[j]), float(b_z[j]), float(c[j])) + slot_rel[j] for j in range(n)]
        if frame == "leader":
            x, z, llx, llz = rel_x, rel_z, np.zeros(T), np.zeros(T)
        else:
            x, z, llx, llz = g["x"], g["z"], lx, lz

    fig = Figure(figsize=size_in, layout=None)
    ax = fig.add_axes((0.07, 0.1, 0.9, 0.78))
    aspect = (size_in[0] * 0.9) / (size_in[1] * 0.78)  # of the axes box: equal scales on x and z
    window = _window(rel_x, rel_z, outlines, slot_rel, aspect)
    if three_d and frame == "inertial":  # offsets from the leader turn with its course: a window for any course
        r = max(abs(v) for v in window)
        window = _window(np.array([-r, r]), np.array([-r, r]), [], np.empty((0, 2)), aspect)
    ax.set_xlim(window[0] + llx[0], window[1] + llx[0])
    ax.set_ylim(window[2] + llz[0], window[3] + llz[0])
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, alpha=0.3)
    title = meta.title or "formation"
    if three_d:
        ax.set_xlabel("ahead of the leader [m]" if frame == "leader" else "x [m]")
        ax.set_ylabel("to the leader's left [m]" if frame == "leader" else "y [m] (to the left of x)")
        kind = "the leader's frame (turning with chi_L)" if frame == "leader" else "inertial"
        fig.suptitle(f"{title}: top view, {kind}", fontsize=11, y=0.985)
        fig.text(0.5, 0.945, TOP_VIEW_NOTE, fontsize=7, ha="center", color="0.3")
    else:
        ax.set_xlabel("x - x_leader [m]" if frame == "leader" else "x [m]")
        ax.set_ylabel("z - z_leader [m]" if frame == "leader" else "z [m]")
        fig.suptitle(f"{title}: {'leader-fixed' if frame == 'leader' else 'inertial'} frame", fontsize=11, y=0.985)

    regions = region_collection([o + np.array([llx[0], llz[0]]) for o in outlines], colors)
    ax.add_collection(regions)
    first_slots = slot_track[0] if slot_track is not None else slot_rel + np.array([llx[0], llz[0]])
    slots = draw_slots(ax, first_slots[:, 0], first_slots[:, 1], colors, label="slot")
    (leader,) = ax.plot([llx[0]], [llz[0]], "+", color="k", ms=10, mew=1.5, zorder=5, label="virtual leader")
    links = LineCollection([], linewidths=1.0, zorder=2)
    ax.add_collection(links)
    trails = [ax.plot([], [], "-", color=colors[j], lw=1.0, alpha=0.8, zorder=3)[0] for j in range(n)]
    followers = ax.scatter(x[0], z[0], c=colors, s=30, zorder=6, edgecolors="k", linewidths=0.4)
    for j in range(min(n, _PAIRS_ALL)):
        ax.plot([], [], "o", color=colors[j], ms=5, label=meta.name(int(uavs[j])))
    ax.plot([], [], "-", color=_RED[:3], label=f"< {meta.collision_radius_m:g} m (collision)")
    ax.plot([], [], "-", color=_ORANGE[:3], label=f"< {2 * meta.collision_radius_m:g} m")
    if not three_d:
        ax.fill([], [], color="k", alpha=0.12, label="region Omega_ib")
    ax.legend(loc="upper left", fontsize=7, ncol=2, framealpha=0.8)
    clock = fig.text(0.07, 0.905, "", fontsize=10, family="monospace")
    worst_text = fig.text(0.97, 0.905, "", fontsize=9, ha="right")

    if n >= 2:
        if three_d:
            _, _, tick_min, tick_pair = separation_3d(ticks, uavs, g["x"], g["y"], g["z"], meta.collision_radius_m)
        else:
            _, tick_min, tick_pair = separation_minima(g["x"], g["z"])
        safe = np.where(np.isfinite(tick_min), tick_min, np.inf)
        worst = np.minimum.accumulate(safe)
        # the tick of the running minimum: where safe reaches a new low
        is_new = np.concatenate([[True], safe[1:] < worst[:-1]])
        worst_at = np.maximum.accumulate(np.where(is_new, np.arange(T), 0))
        worst_pair = uavs[tick_pair[worst_at]]
    else:
        worst, worst_at, worst_pair = np.full(T, np.inf), np.zeros(T, int), np.zeros((T, 2), int)
    pairs = np.column_stack(np.triu_indices(n, k=1)) if n <= _PAIRS_ALL else None
    frame_times = ticks[0] + np.arange(count) * (speed / fps)
    anim = FormationAnimation(
        fig=fig,
        ticks=ticks,
        frame_ticks=np.array([0] * count, dtype=int),
        speed=float(speed),
        fps=int(fps),
        frame=frame,
        uavs=uavs,
        followers=followers,
        trails=trails,
        regions=regions,
        slots=slots,
        leader=leader,
        links=links,
        clock=clock,
        worst=worst_text,
        _x=x,
        _z=z,
        _lx=llx,
        _lz=llz,
        _outlines=outlines,
        _slot_rel=slot_rel,
        _pairs=pairs,
        _window=window,
        _worst=worst,
        _worst_at=worst_at,
        _worst_pair=worst_pair,
        _radius=meta.collision_radius_m,
        _slot_track=slot_track,
        _depth=depth,
    )
    # tick_at of every frame time, at once
    at = np.searchsorted(ticks, frame_times + 1e-9 * np.maximum(1.0, np.abs(frame_times)), side="right") - 1
    anim.frame_ticks = np.maximum(at, 0).astype(int)
    anim.show(0)
    return anim


def _writer(path: Path, fps: int) -> tuple[object, Path, str]:
    """(matplotlib writer, the path it writes, a note): FFMpegWriter for ``.mp4`` with imageio-ffmpeg's binary,
    Pillow for ``.gif``, and Pillow to ``path`` with ``.gif`` when no ffmpeg can be had."""
    from matplotlib.animation import FFMpegWriter, PillowWriter

    if path.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg

            exe = imageio_ffmpeg.get_ffmpeg_exe()
        except (ImportError, RuntimeError, OSError) as exc:
            gif = path.with_suffix(".gif")
            return PillowWriter(fps=fps), gif, f"no ffmpeg ({type(exc).__name__}: {exc}); wrote a GIF instead"
        writer = FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p", "-preset", "veryfast"])
        writer.bin_path = lambda: exe  # type: ignore[method-assign]  # imageio-ffmpeg's binary, not the PATH's
        return writer, path, ""
    return PillowWriter(fps=fps), path, ""


class _Stopped(KeyboardInterrupt):
    """An interruption by ``signum`` (the command line reads ``signum``, as of ``testbed.flight.interrupts``')."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def deferred_interrupts() -> Iterator[Callable[[], None]]:
    """Within the block SIGINT and SIGTERM are only noted; the block gets ``check``, which raises the interruption
    noted (KeyboardInterrupt for SIGINT, a KeyboardInterrupt with ``signum`` for SIGTERM), to call where stopping
    is safe, e.g. between frames; one noted and not yet raised is raised when the block ends, in place of any
    error the block raised (a pipe to an ffmpeg that the same Ctrl-C stopped first).

    Why: matplotlib's Agg renderer turns an interruption raised inside it into ``ValueError: Invalid bounding box``
    (seen once in 40 interrupted renders), a traceback instead of exit 130.  A handler that was ignoring a signal
    (``nohup``) keeps ignoring it; outside the main thread nothing changes.
    """
    noted: list[int] = []

    def note(signum: int, frame: object) -> None:
        noted.append(signum)

    def interruption() -> KeyboardInterrupt:
        signum = noted[0]
        noted.clear()
        return KeyboardInterrupt() if signum == signal.SIGINT else _Stopped(signum)

    def check() -> None:
        if noted:
            raise interruption()

    previous: dict[int, object] = {}
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(sig) is not signal.SIG_IGN:
                previous[int(sig)] = signal.signal(sig, note)
    except ValueError:  # not the main thread: signals are the main thread's
        pass
    try:
        yield check
    except BaseException:
        if not noted:
            raise
        raise interruption() from None
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)  # type: ignore[arg-type]
    check()


def _abort(writer: object) -> None:
    """Stop ``writer`` without finishing its file: ffmpeg is killed (it would otherwise close a playable partial
    video), Pillow's frames are dropped."""
    proc = getattr(writer, "_proc", None)  # FFMpegWriter's ffmpeg
    if proc is None:
        return
    with contextlib.suppress(OSError):
        proc.kill()
    with contextlib.suppress(OSError, subprocess.SubprocessError, ValueError):
        proc.communicate(timeout=10)  # reaps it and closes its pipes


def save_animation(
    anim: FormationAnimation,
    path: Path,
    *,
    dpi: float = 100.0,
    progress: Callable[[float, float], None] | None = None,
) -> tuple[Path, float, str]:
    """Render every frame of ``anim`` into ``path`` (``.mp4`` or ``.gif``), whole or not at all.

    The frames go into a temporary file beside the video (:func:`testbed.files.writing.atomic_output`), renamed
    onto it once the writer has finished; an error or an interrupt (Ctrl-C, SIGTERM) before that stops the
    writer, removes the temporary file and leaves an earlier video of that name as it was.

    Args:
        anim: from :func:`build_animation`.
        path: the video file.
        dpi: pixels per inch of the figure (960 x 540 pixels at 100 for the default size).
        progress: called as ``progress(fraction done, flight time of the frame)`` after each frame.

    Returns:
        (the file written, the wall time of the render [s], a note: why a GIF was written instead, or "").

    Raises:
        OSError: the file could not be written, or ffmpeg failed (the caller turns it into one line).
        KeyboardInterrupt: an interrupt, after the temporary file is removed.
    """
    from testbed.files.writing import atomic_output

    writer, out, note = _writer(Path(path), anim.fps)
    total = anim.n_frames
    opaque = {"facecolor": anim.fig.get_facecolor(), "transparent": False}  # as FuncAnimation.save passes
    t0 = time.perf_counter()
    with atomic_output(out) as tmp:
        try:
            with deferred_interrupts() as check:  # an interrupt stops the render between two frames
                writer.setup(anim.fig, str(tmp), dpi)  # type: ignore[attr-defined]
                for k in range(total):
                    check()
                    anim.update(k)
                    writer.grab_frame(**opaque)  # type: ignore[attr-defined]
                    if progress is not None:
                        progress((k + 1) / total, float(anim.ticks[anim.frame_ticks[k]]))
            writer.finish()  # type: ignore[attr-defined]  # encoding or waiting for ffmpeg: no Agg, interruptible
        except subprocess.CalledProcessError as exc:
            raise OSError(errno.EIO, f"ffmpeg exited with status {exc.returncode}") from None
        except BaseException:
            _abort(writer)
            raise
    return out, time.perf_counter() - t0, note
