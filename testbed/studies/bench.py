"""``formation bench``: the testbed measured against the JSBSim floor.

What is measured (every figure is the median of several repetitions taken in this one run, so that
ratios hold on a noisy machine):

* **floor**: JSBSim alone stepping n aircraft (one :class:`~fdm_bridge.jsbsim_plant.JSBSimFollower`
  each, trimmed at 30 m/s, inputs held) with ``fdm.run()`` in a plain loop, for as many FDM steps as
  the scenario (ticks x substeps per follower, in the plant's order: per tick, each follower's
  substeps).  Building and trimming the instances is not timed.
* **full**: :func:`testbed.flight.run.run_scenario` (plant, bridge, controller, logging; the log in a
  temporary folder, no plots) on JSBSim and on the simplified plant.  ``wall_s`` is the control loop
  (``RunResult.timing["loop_s"]``: what the floor is compared with); ``total_s`` is the whole call
  (also building the plant, trimming, reading the log back and the summary).
* per tick and per follower: microseconds in plant, bridge, controller and logging (from
  ``RunResult.timing``), and ``other`` = loop minus those four (envelope checks, loop overhead);
* ``overhead = (wall_s - floor_s) / floor_s`` (JSBSim only) and the real-time factor
  ``rtf = simulated seconds / wall_s`` (``rtf_total`` with ``total_s``);
* assignment time (:func:`controller.assignment.assign`, ``ray_scan`` and ``hungarian``) on generated
  formations (:func:`testbed.studies.formation_generator.formation_points`, LFRF) of n = 100 and 1000;
* peak memory of one n = 256 JSBSim run in a subprocess (``python -c``), read from
  ``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss`` (KiB on Linux);
* the 3-D loop against the 2-D loop (:func:`measure_three_d`): ``scenarios/paper_diamond.yaml`` and its y = 0
  twin ``scenarios/3d/diamond_in_3d.yaml`` (the like-for-like pair), and ``scenarios/3d/orbit.yaml`` (a V that
  turns, after 10 s straight) against the same 2-D flight, on each plant, the same duration, the repetitions
  interleaved: microseconds per follower-tick of the loop and of each phase, and the 3-D / 2-D ratio.

``formation bench --animate`` measures only the replay's render time (:func:`measure_animation`):
``formation animate`` of a 60 s paper_diamond log at 10x to MP4 and to GIF, each a subprocess timed whole.

The formations are :func:`testbed.studies.formation_generator.generate_formation` (seed 0) and
``scenarios/paper_diamond.yaml``.  ``--quick`` flies short flights with 3 repetitions; the full bench
flies the paper's 60 s and shorter generated flights, chosen to keep its wall time (printed as ``bench wall
time``) short (both plans are printed with the table and stored in the JSON).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fdm_bridge.registry import plant_names

__all__ = [
    "BenchPlan",
    "QUICK",
    "FULL",
    "run_bench",
    "format_table",
    "measure_floor",
    "measure_run",
    "measure_assignment",
    "measure_memory",
    "measure_animation",
    "measure_three_d",
    "format_animation",
    "format_three_d",
    "paper_scenario_path",
    "without_preflight_lines",
]

PHASES = ("plant", "bridge", "controller", "logging")


@dataclass(frozen=True)
class BenchPlan:
    """What one bench flies.

    Attributes:
        repetitions: repetitions of each paper and n <= 64 figure.
        paper_s: duration of the paper scenario [s].
        scaling: (n, duration [s], repetitions) of each generated formation.
        assignment_n: sizes of the assignment timings.
        assignment_repetitions: repetitions of each assignment timing.
        memory_n, memory_s: the followers and duration [s] of the peak-memory run (one run).
    """

    repetitions: int
    paper_s: float
    scaling: tuple[tuple[int, float, int], ...]
    assignment_n: tuple[int, ...] = (100, 1000)
    assignment_repetitions: int = 5
    memory_n: int = 256
    memory_s: float = 60.0
    variants_s: float = 20.0
    variants_repetitions: int = 5
    campaign_runs: int = 0
    campaign_s: float = 60.0
    campaign_rounds: int = 3
    three_d_s: float = 60.0
    three_d_repetitions: int = 5


QUICK = BenchPlan(
    repetitions=3,
    paper_s=2.0,
    scaling=((4, 1.0, 3), (16, 1.0, 3), (64, 0.5, 3), (256, 0.5, 1)),
    assignment_repetitions=3,
    memory_s=1.0,
    variants_s=2.0,
    variants_repetitions=3,
    three_d_s=2.0,
    three_d_repetitions=3,
)
"""``--quick``: short flights, a check that every figure is produced (n = 256: one repetition, since building
and trimming 256 JSBSim instances is much of its time)."""

FULL = BenchPlan(
    repetitions=5,
    paper_s=60.0,
    scaling=((4, 30.0, 5), (16, 20.0, 5), (64, 10.0, 5), (256, 5.0, 3)),
    assignment_repetitions=5,
    memory_s=60.0,
    campaign_runs=12,
)
"""The full bench: the flights behind the figures of docs/performance.md."""

VARIANTS = (
    # (label, the scenario's controller fields): each comparison variant of docs/controller.md
    ("position_law backstepping", {"position_law": "backstepping"}),
    ("position_law apf", {"position_law": "apf"}),
    ("thrust_saturation asbc", {"thrust_saturation": "asbc"}),
    ("thrust_saturation none", {"thrust_saturation": "none"}),
    ("elevator_saturation dsbc", {"elevator_saturation": "dsbc"}),
    ("elevator_saturation asbc", {"elevator_saturation": "asbc"}),
    ("elevator_saturation none", {"elevator_saturation": "none"}),
)
"""Flown on the paper scenario, simplified plant (its compiled loop shows the controller's cost best)."""

GOALS = (
    # (key, what, comparison, threshold): the speed goals the testbed is held to
    ("paper_jsbsim_rtf", "paper scenario on JSBSim: rtf", ">=", 60.0),
    ("overhead_n4", "overhead, n = 4 on JSBSim (paper and generated; the largest)", "<=", 3.0),
    ("overhead_n64_up", "overhead, n >= 64 on JSBSim (the largest)", "<=", 0.5),
    ("n256_jsbsim_rtf", "n = 256 on JSBSim: rtf (the smallest, memory run included)", ">=", 1.0),
    ("memory_mib", "n = 256 on JSBSim: peak memory [MiB]", "<", 2048.0),
    ("simplified_speedup", "paper scenario: simplified loop faster than JSBSim by", ">=", 5.0),
    ("ray_scan_1000_s", "ray-scan assignment, n = 1000 [s]", "<", 1.0),
    ("variants_ratio", "comparison variants: loop / the paper law's loop (the largest)", "<=", 1.5),
    ("conditions_ratio", "paper on JSBSim in light turbulence with RTK noise: loop / the still-air loop", "<=", 1.2),
    ("campaign_speedup", "sweep of 60 s paper runs on JSBSim: 2 workers' runs/s / serial runs/s", ">=", 1.7),
    ("campaign_scheduling", "sweep, 1 worker: scheduling per run / a 60 s paper run's time", "<", 0.05),
    *(
        (
            f"three_d_ratio_{plant}",
            f"3-D loop / 2-D loop per follower-tick, paper diamond and its y = 0 twin on {plant}",
            "<=",
            1.3,
        )
        for plant in ("jsbsim", "simplified")
    ),
)
ANIMATION_GOAL = ("animation_mp4_s", "animation of paper_diamond, 60 s at 10x, render time [s]", "<", 60.0)
"""The animation's speed goal, judged by ``formation bench --animate`` on the MP4 (the default output)."""


PREFLIGHT_PREFIX = "formation preflight: "
"""How :func:`testbed.flight.run.fly_plan` starts each risky pre-flight finding it prints on stderr."""


class _DropPreflightLines(io.TextIOBase):
    """A text stream that passes every whole line on to ``target`` except those starting with
    :data:`PREFLIGHT_PREFIX`; a last line without its newline goes on at :meth:`flush`."""

    def __init__(self, target) -> None:
        super().__init__()
        self._target = target
        self._pending = ""

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        *lines, self._pending = (self._pending + text).split("\n")
        for line in lines:
            if not line.startswith(PREFLIGHT_PREFIX):
                self._target.write(line + "\n")
        return len(text)

    def flush(self) -> None:
        if self._pending and not self._pending.startswith(PREFLIGHT_PREFIX):
            self._target.write(self._pending)
        self._pending = ""
        self._target.flush()


@contextlib.contextmanager
def without_preflight_lines() -> Iterator[None]:
    """stderr without the run's pre-flight findings, for the bench's own flights: they are short on purpose
    (every follower still on its way at the end: risky ``transit``), so each run would print the same lines; the
    findings stay in each result's plan.  Every other line (a warning, an error) still reaches stderr."""
    stream = _DropPreflightLines(sys.stderr)
    try:
        with contextlib.redirect_stderr(stream):
            yield
    finally:
        stream.flush()


def _fly(scenario, **options):
    """:func:`testbed.flight.run.run_scenario` without its pre-flight lines (:func:`without_preflight_lines`)."""
    from testbed.flight.run import run_scenario

    with without_preflight_lines():
        return run_scenario(scenario, **options)


def paper_scenario_path() -> Path:
    """``scenarios/paper_diamond.yaml`` of the source tree (editable install), else of the working folder."""
    here = Path(__file__).resolve().parents[2] / "scenarios" / "paper_diamond.yaml"
    return here if here.is_file() else Path("scenarios") / "paper_diamond.yaml"


def _median(values) -> float:
    return float(statistics.median(values))


def _say(progress: Callable[[str], None] | None, text: str) -> None:
    if progress is not None:
        progress(text)


# ----------------------------------------------------------------------------------------------------------
# the pieces
# ----------------------------------------------------------------------------------------------------------


def measure_floor(
    n: int,
    fdm_steps: int,
    substeps: int,
    origin_altitude_m: float,
    fdm_dt_s: float,
    repetitions: int,
    airspeed_mps: float = 30.0,
    realism=None,
) -> dict:
    """JSBSim alone: n trimmed aircraft, inputs held, ``fdm.run()`` ``fdm_steps`` times each.

    The loop is the plant's order without any property I/O: per control tick, each follower's
    ``substeps`` FDM steps.  Returns ``floor_s`` (median [s]), every repetition, and
    ``us_per_fdm_step`` (median floor per follower per FDM step [us]).  ``realism`` None = the JSBSim
    plant's default (servo, thrust lag and stall on).
    """
    from fdm_bridge.jsbsim_plant import JSBSimFollower, trim_jsbsim
    from fdm_bridge.options import RealismOptions

    realism = realism if realism is not None else RealismOptions()
    followers = [JSBSimFollower(realism=realism, dt_s=fdm_dt_s) for _ in range(n)]
    t = trim_jsbsim(airspeed_mps, 0.0, origin_altitude_m, realism=realism, session=followers[0])
    runs = [f.session.fdm.run for f in followers]
    ticks, rest = divmod(int(fdm_steps), int(substeps))
    if rest:
        raise ValueError(f"fdm_steps = {fdm_steps} is not a multiple of substeps = {substeps}")
    times = []
    for _ in range(repetitions):
        for f in followers:
            f.set_initial_state(
                x0=0.0,
                altitude_m=origin_altitude_m,
                V=airspeed_mps,
                gamma=0.0,
                alpha=t.alpha_rad,
                elevator=t.elevator_rad,
                thrust=t.thrust_n,
            )
            f.command(t.thrust_n, t.elevator_rad)
        sub = range(substeps)
        t0 = time.perf_counter()
        for _ in range(ticks):
            for run in runs:
                for _ in sub:
                    run()
        times.append(time.perf_counter() - t0)
    del runs, followers
    floor = _median(times)
    return {"floor_s": floor, "floor_reps_s": times, "us_per_fdm_step": 1e6 * floor / (n * fdm_steps)}


def measure_run(scenario, plant: str, duration_s: float, repetitions: int) -> dict:
    """:func:`testbed.flight.run.run_scenario` ``repetitions`` times; medians of the loop and of each phase.

    Returns wall_s (loop), total_s (whole call), rtf, rtf_total, ticks, n, us_per_tick and
    us_per_tick_per_follower (plant, bridge, controller, logging, other), the repetitions' wall_s,
    and whether every repetition flew to the end.
    """
    loops, totals, ok, ticks, messages = [], [], True, 0, set()
    phases: dict[str, list[float]] = {p: [] for p in (*PHASES, "other")}
    fused = False  # plant and controller in one compiled call (testbed.flight.closed_loop): plant reads 0
    workers = 1  # processes stepping JSBSim (fdm_bridge.jsbsim_workers)
    n = scenario.n
    for _ in range(repetitions):
        t0 = time.perf_counter()
        result = _fly(scenario, plant=plant, duration_s=duration_s, out_dir=None, plots=False)
        totals.append(time.perf_counter() - t0)
        tm: dict[str, Any] = dict(result.timing)
        fused = fused or bool(tm.get("fused"))
        workers = int(tm.get("workers", 1))
        ticks = int(tm["ticks"])
        loops.append(float(tm["loop_s"]))
        for p in PHASES:
            phases[p].append(float(tm.get(f"{p}_s", 0.0)))
        phases["other"].append(max(0.0, float(tm["loop_s"]) - sum(float(tm.get(f"{p}_s", 0.0)) for p in PHASES)))
        ok = ok and result.success
        if not result.success:
            messages.add(result.message)
        del result
    wall, total = _median(loops), _median(totals)
    per_tick = {p: 1e6 * _median(v) / ticks for p, v in phases.items()}
    out = {
        "n": n,
        "plant": plant,
        "duration_s": float(duration_s),
        "repetitions": repetitions,
        "ticks": ticks,
        "wall_s": wall,
        "total_s": total,
        "rtf": duration_s / wall,
        "rtf_total": duration_s / total,
        "us_per_tick": per_tick,
        "us_per_tick_per_follower": {p: v / n for p, v in per_tick.items()},
        "wall_reps_s": loops,
        "flew": ok,
        "fused": fused,
        "workers": workers,
    }
    if messages:
        out["messages"] = sorted(messages)
    return out


def measure_full_and_floor(
    scenario,
    plant: str,
    duration_s: float,
    repetitions: int,
    progress: Callable[[str], None] | None = None,
    label: str = "",
) -> dict:
    """:func:`measure_run` and, on JSBSim, :func:`measure_floor` for the same FDM steps; the ratios."""
    rates = scenario.rates.to_plant_rates()
    _say(progress, f"bench: {label} on {plant}, {duration_s:g} s x {repetitions}")
    row = measure_run(scenario, plant, duration_s, repetitions)
    if plant == "jsbsim":
        steps = row["ticks"] - 1  # the loop's last tick logs and stops without stepping
        floor = measure_floor(
            scenario.n,
            steps * rates.substeps,
            rates.substeps,
            scenario.origin_altitude_m,
            rates.fdm_dt_s,
            repetitions,
            realism=scenario.realism,
        )
        row.update(floor)
        row["overhead"] = (row["wall_s"] - floor["floor_s"]) / floor["floor_s"]
    else:
        row.update(floor_s=None, floor_reps_s=None, us_per_fdm_step=None, overhead=None)
    row["peak_mib"] = None
    return row


def measure_variants(
    scenario, duration_s: float, repetitions: int, progress: Callable[[str], None] | None = None
) -> list[dict]:
    """The paper law and each of :data:`VARIANTS` on ``scenario``'s simplified plant: loop medians and
    the ratio to the paper law's loop (the same plant, ticks and log: the difference is the law)."""
    import dataclasses

    rows = []
    base = None
    for label, fields in (("paper (23), idsbc", {}), *VARIANTS):
        variant = dataclasses.replace(scenario, controller=dataclasses.replace(scenario.controller, **fields))
        _say(progress, f"bench: variant {label}, simplified, {duration_s:g} s x {repetitions}")
        row = measure_run(variant, "simplified", duration_s, repetitions)
        base = base or row["wall_s"]
        rows.append(
            {
                "variant": label,
                "wall_s": row["wall_s"],
                "ratio": row["wall_s"] / base,
                "flew": row["flew"],
                "ticks": row["ticks"],
            }
        )
    return rows


CONDITIONS = {"wind": {"turbulence": {"level": "light"}}, "sensor_preset": "rtk"}
"""The real conditions the bench flies (the conditions' speed goal: turbulence and noise on)."""


CONDITIONS_PAIR_S = 20.0
"""Simulated seconds of each flight of a still-air / real-conditions pair (:func:`measure_conditions`)."""


def measure_conditions(scenario, pairs: int, progress: Callable[[str], None] | None = None) -> dict:
    """``scenario`` on JSBSim in still air and under :data:`CONDITIONS`, flown back to back ``pairs`` times
    (:data:`CONDITIONS_PAIR_S` each): the median of the pairs' loop ratios, and the medians of the loops.  This
    machine's speed drifts between seconds and minutes; a pair flown back to back sees one
    speed, and the median of many pairs' ratios is robust to the pairs that do not.  The field's build time is
    outside the loop and reported."""
    import dataclasses

    from testbed.conditions.disturbances_block import DisturbancesSpec
    from testbed.conditions.flight_conditions import build_conditions
    from testbed.scenario.schema import build

    disturbed = dataclasses.replace(scenario, disturbances=build(DisturbancesSpec, CONDITIONS, "disturbances"))
    _say(
        progress,
        f"bench: {scenario.name} on jsbsim in still air and in light turbulence with RTK noise, {pairs} pairs of "
        f"{CONDITIONS_PAIR_S:g} s",
    )
    loops: dict[str, list[float]] = {"still": [], "conditions": []}
    flew = True
    for _ in range(pairs):
        for key, flight in (("still", scenario), ("conditions", disturbed)):
            result = _fly(flight, plant="jsbsim", duration_s=CONDITIONS_PAIR_S, out_dir=None, plots=False)
            loops[key].append(float(result.timing["loop_s"]))
            flew = flew and result.success
    t0 = time.perf_counter()
    resolved = disturbed.resolved()
    build_conditions(
        resolved, int(round(resolved.duration_s * resolved.rates.control_hz)), 1.0 / resolved.rates.control_hz, 2.0
    )
    ratios = [c / s for s, c in zip(loops["still"], loops["conditions"])]
    return {
        "conditions": CONDITIONS,
        "pairs": pairs,
        "pair_s": CONDITIONS_PAIR_S,
        "wall_s": _median(loops["conditions"]),
        "still_air_wall_s": _median(loops["still"]),
        "ratio": _median(ratios),
        "pair_ratios": ratios,
        "build_s": time.perf_counter() - t0,
        "flew": flew,
        "reps_s": loops,
    }


THREE_D_PAIRS = (
    # (label, 2-D scenario, 3-D scenario, like for like): relative to the scenarios folder
    ("diamond, y = 0 twin", "paper_diamond.yaml", "3d/diamond_in_3d.yaml", True),
    ("turning: orbit (V of 4) against the diamond", "paper_diamond.yaml", "3d/orbit.yaml", False),
)
"""The 2-D / 3-D pairs of :func:`measure_three_d`.  The first is the like-for-like comparison: the paper's diamond
(n = 4) and the same diamond written in 3-D with y = 0 (the twin's leader is straight and level, the paper's
climbs and descends 0.1 sin(0.2 t) m/s: a difference in the flight, not in the loop's work per tick).  The second
turns (10 s straight, then an orbit of radius 300 m): the same n and duration, but another formation, so it shows
what turning costs on top, not a like-for-like ratio."""


def _per_follower_tick(timings: list[dict], n: int) -> dict:
    """Medians over ``timings`` (each a ``RunResult.timing``) of the loop and of each phase, in us per
    follower-tick (``other`` = loop minus the four phases)."""
    out = {}
    for key in ("loop", *PHASES, "other"):
        values = []
        for tm in timings:
            if key == "other":
                value = max(0.0, float(tm["loop_s"]) - sum(float(tm.get(f"{p}_s", 0.0)) for p in PHASES))
            else:
                value = float(tm.get(f"{key}_s", 0.0))
            values.append(1e6 * value / (int(tm["ticks"]) * n))
        out[key] = _median(values)
    return out


def measure_three_d(duration_s: float, repetitions: int, progress: Callable[[str], None] | None = None) -> dict:
    """The 3-D loop's cost per follower-tick against the 2-D loop's, on each registered plant (:data:`THREE_D_PAIRS`).

    Per plant, ``repetitions`` rounds; each round flies the 2-D scenario and every 3-D one, ``duration_s`` each
    (the order rotated round by round, so that neither side always flies first on a machine whose speed drifts);
    the 2-D flight of a round is shared by the pairs.  Per flight: loop / ticks / n, and plant, bridge,
    controller, logging and other the same way (:data:`PHASES`, as the bench's rows).  Per pair and plant:
    the medians of each side, ``ratio`` = the median of the rounds' loop ratios (3-D / 2-D, per follower-tick),
    ``phase_ratios`` = the ratios of the phases' medians.  The goal (:data:`GOALS`, ``three_d_ratio_<plant>``)
    is judged on the first pair's ratio.
    """
    from testbed.scenario.loading import load_scenario

    folder = paper_scenario_path().parent
    scenarios = {name: load_scenario(folder / name) for _, a, b, _ in THREE_D_PAIRS for name in (a, b)}
    names = list(scenarios)
    out: dict = {"duration_s": float(duration_s), "repetitions": int(repetitions), "pairs": []}
    timings: dict[str, dict[str, list[dict]]] = {}
    flew: dict[str, dict[str, bool]] = {}
    for plant in plant_names():
        _say(
            progress,
            f"bench: 3-D against 2-D on {plant}: {', '.join(Path(nm).stem for nm in names)}, "
            f"{duration_s:g} s x {repetitions}, interleaved",
        )
        timings[plant] = {nm: [] for nm in names}
        flew[plant] = {nm: True for nm in names}
        for nm in names:  # a warm-up of each (the 3-D code's first call), not counted
            _fly(scenarios[nm], plant=plant, duration_s=0.1, out_dir=None, plots=False)
        for k in range(repetitions):
            for nm in names[k % len(names) :] + names[: k % len(names)]:
                result = _fly(scenarios[nm], plant=plant, duration_s=duration_s, out_dir=None, plots=False)
                timings[plant][nm].append(dict(result.timing))
                flew[plant][nm] = flew[plant][nm] and bool(result.success)
                del result
    for label, name_2d, name_3d, like in THREE_D_PAIRS:
        pair: dict = {
            "pair": label,
            "scenario_2d": scenarios[name_2d].name,
            "scenario_3d": scenarios[name_3d].name,
            "n_2d": scenarios[name_2d].n,
            "n_3d": scenarios[name_3d].n,
            "like_for_like": like,
            "plants": {},
        }
        for plant in plant_names():
            a, b = timings[plant][name_2d], timings[plant][name_3d]
            two, three = _per_follower_tick(a, scenarios[name_2d].n), _per_follower_tick(b, scenarios[name_3d].n)
            rounds = [
                (float(t3["loop_s"]) / (int(t3["ticks"]) * scenarios[name_3d].n))
                / (float(t2["loop_s"]) / (int(t2["ticks"]) * scenarios[name_2d].n))
                for t2, t3 in zip(a, b)
            ]
            pair["plants"][plant] = {
                "us_per_follower_tick_2d": two,
                "us_per_follower_tick_3d": three,
                "ratio": _median(rounds),
                "round_ratios": rounds,
                "phase_ratios": {p: (three[p] / two[p] if two[p] > 0 else None) for p in two},
                "fused_2d": any(bool(t.get("fused")) for t in a),
                "fused_3d": any(bool(t.get("fused")) for t in b),
                "ticks": int(b[0]["ticks"]) if b else 0,
                "flew": flew[plant][name_2d] and flew[plant][name_3d],
            }
        out["pairs"].append(pair)
    return out


def format_three_d(three_d: dict) -> list[str]:
    """The 3-D / 2-D table (:func:`measure_three_d`) as lines."""
    lines = [
        "",
        f"3-D loop against the 2-D loop ({three_d['duration_s']:g} s flights, {three_d['repetitions']} rounds "
        "interleaved; us per follower-tick, medians; ratio = median of the rounds' loop ratios):",
        "",
        "| pair | plant | side | loop | plant | bridge | controller | logging | other | 3-D / 2-D |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for pair in three_d["pairs"]:
        for plant, r in pair["plants"].items():
            for side in ("2d", "3d"):
                pf = r[f"us_per_follower_tick_{side}"]
                fused = r[f"fused_{side}"]
                cells = [
                    pair["pair"],
                    plant,
                    f"{'2-D' if side == '2d' else '3-D'} {pair[f'scenario_{side}']}",
                    _num(pf["loop"]),
                    *("(in controller)" if p == "plant" and fused else _num(pf[p]) for p in (*PHASES, "other")),
                    _num(r["ratio"], ".3f") if side == "3d" else "",
                ]
                lines.append("| " + " | ".join(cells) + " |" + ("" if r["flew"] else "  (did not fly to the end)"))
            ratios = [_num(r["phase_ratios"][p], ".2f") for p in ("loop", *PHASES, "other")]
            lines.append("| | | 3-D / 2-D of the medians | " + " | ".join(ratios) + " | |")
    lines.append(
        "the diamond pair is the like-for-like comparison (the same diamond, y = 0; the goal is judged on it); "
        "the turning pair flies another formation (a V that orbits after 10 s straight) against the same 2-D flight"
    )
    return lines


def measure_campaign(
    runs: int, duration_s: float, rounds: int = 3, progress: Callable[[str], None] | None = None
) -> dict:
    """Throughput of ``formation sweep``: ``runs`` runs of the paper scenario on JSBSim (``duration_s`` each;
    seeds 0 .. runs - 1, which in still air fly the same), in ``rounds`` rounds of: flown one after the other in
    this process, then as a sweep on a new LocalCluster of 2 and of 1 workers.  A sweep is timed from the first
    run handed out to the last row back (the cluster's start and the workers' warm-up are before).  The rounds
    interleave the three because this machine's speed drifts over a minute; each figure is
    the median over the rounds of that round's figure.  ``scheduling_fraction``: with 1 worker, the sweep's time
    per run beyond what the runs themselves took in the worker, over the serial time of one run."""
    import statistics
    import tempfile

    from testbed.campaigns.dask_runs import SweepStore, fly_run, run_campaign, warm_up, warm_up_runs
    from testbed.campaigns.sweep_file import expand, load_sweep

    _say(
        progress,
        f"bench: sweep throughput, {runs} paper runs of {duration_s:g} s on jsbsim: serial, 2 and 1 workers, "
        f"{rounds} rounds",
    )
    per_round: list[dict] = []
    flew = True
    with tempfile.TemporaryDirectory(prefix="formation-bench-sweep-") as tmp:
        path = Path(tmp) / "sweep.yaml"
        path.write_text(
            f"name: bench\nbase: {paper_scenario_path().as_posix()}\nplant: jsbsim\nseeds: {runs}\n"
            f"set: {{duration_s: {duration_s!r}}}\n",
            encoding="utf-8",
        )
        specs = expand(load_sweep(path))
        warm_up(warm_up_runs(specs))
        for _ in range(rounds):
            t0 = time.perf_counter()
            flew = all(fly_run(r, logs=False)["row"]["status"] == "ok" for r in specs) and flew
            fig = {"serial_s": time.perf_counter() - t0}
            for workers in (2, 1):
                outcome = run_campaign(
                    specs, SweepStore(Path(tmp) / f"w{workers}", resume=False), False, workers=workers
                )
                flew = flew and all(r["status"] == "ok" for r in outcome.rows)
                fig[f"workers_{workers}_s"] = outcome.runs_wall_s
                fig[f"workers_{workers}_run_s"] = sum(r["wall_s"] for r in outcome.rows) / runs
            per_round.append(fig)
    med = {k: statistics.median(f[k] for f in per_round) for k in per_round[0]}
    speedups = [f["serial_s"] / f["workers_2_s"] for f in per_round]
    scheduling = [(f["workers_1_s"] / runs - f["workers_1_run_s"]) / (f["serial_s"] / runs) for f in per_round]
    return {
        "runs": runs,
        "duration_s": duration_s,
        "rounds": per_round,
        "flew": flew,
        "serial_runs_per_s": runs / med["serial_s"],
        "workers_1_runs_per_s": runs / med["workers_1_s"],
        "workers_2_runs_per_s": runs / med["workers_2_s"],
        "run_s_in_worker": med["workers_1_run_s"],
        "speedup_2_workers": statistics.median(speedups),
        "speedups": speedups,
        "scheduling_s_per_run": statistics.median(f["workers_1_s"] / runs - f["workers_1_run_s"] for f in per_round),
        "scheduling_fraction": statistics.median(scheduling),
    }


def measure_assignment(sizes=(100, 1000), repetitions: int = 5, seed: int = 0) -> dict:
    """Median seconds of ``assign(starts, slots, method)`` for ray_scan and hungarian, keyed by str(n).

    ray_scan includes its check of Assumptions 2-3 (:func:`~controller.assignment.check_assumptions`).
    """
    from controller.assignment import assign
    from testbed.studies.formation_generator import formation_points

    out: dict[str, dict[str, float]] = {"ray_scan": {}, "hungarian": {}}
    for n in sizes:
        starts, slots = formation_points(int(n), seed=seed)
        for method in out:
            times = []
            for _ in range(repetitions):
                t0 = time.perf_counter()
                assign(starts, slots, method=method)
                times.append(time.perf_counter() - t0)
            out[method][str(int(n))] = _median(times)
    return out


_MEMORY_CHILD = """\
import json, resource, sys, time
from testbed.studies.formation_generator import generate_formation
from testbed.flight.run import run_scenario
from testbed.studies.bench import without_preflight_lines
t0 = time.perf_counter()
with without_preflight_lines():
    r = run_scenario(generate_formation({n}), plant="jsbsim", duration_s={duration!r}, out_dir=None, plots=False)
total = time.perf_counter() - t0
print("BENCH-MEMORY " + json.dumps({{"timing": r.timing, "total_s": total, "success": r.success,
      "message": r.message, "self_maxrss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}}))
"""


def measure_memory(n: int = 256, duration_s: float = 60.0, timeout_s: float = 3600.0) -> dict:
    """Peak RSS of one JSBSim run of a generated formation, in a subprocess.

    ``peak_mib`` = ``getrusage(RUSAGE_CHILDREN).ru_maxrss`` after the child ends (KiB on Linux) / 1024:
    the largest resident set of any waited-for child, so this must be the largest child the process
    has run; ``child_self_mib`` is the child's own report, as a check.  If the run stepped JSBSim in
    worker processes (:mod:`fdm_bridge.jsbsim_workers`), ``peak_mib`` is instead the child's own
    peak plus the workers' peaks (an upper bound: it counts the pages they share twice).  Also the
    run's timing.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    code = _MEMORY_CHILD.format(n=int(n), duration=float(duration_s))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout_s)
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("BENCH-MEMORY ")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"the memory run (n = {n}, {duration_s:g} s) failed: {tail}")
    child = json.loads(lines[-1][len("BENCH-MEMORY ") :])
    tm = child["timing"]
    ticks = int(tm["ticks"])
    per_tick = {p: 1e6 * float(tm.get(f"{p}_s", 0.0)) / ticks for p in PHASES}
    per_tick["other"] = max(0.0, 1e6 * float(tm["loop_s"]) / ticks - sum(per_tick.values()))
    return {
        "n": int(n),
        "plant": "jsbsim",
        "duration_s": float(duration_s),
        "repetitions": 1,
        "ticks": ticks,
        "peak_mib": (
            after / 1024.0
            if not tm.get("worker_peak_rss_mib")
            else child["self_maxrss_kib"] / 1024.0 + float(tm["worker_peak_rss_mib"])
        ),
        "child_self_mib": child["self_maxrss_kib"] / 1024.0,
        "workers": int(tm.get("workers", 1)),
        "children_peak_before_mib": before / 1024.0,
        "wall_s": float(tm["loop_s"]),
        "total_s": float(child["total_s"]),
        "rtf": duration_s / float(tm["loop_s"]),
        "rtf_total": duration_s / float(child["total_s"]),
        "us_per_tick": per_tick,
        "us_per_tick_per_follower": {p: v / n for p, v in per_tick.items()},
        "flew": bool(child["success"]),
    }


def measure_animation(
    duration_s: float = 60.0, speed: float = 10.0, repetitions: int = 3, progress: Callable[[str], None] | None = None
) -> dict:
    """The render time of ``formation animate``: paper_diamond flown ``duration_s`` on the simplified plant (the
    animation draws the log, whichever plant wrote it), then ``formation animate LOG --speed SPEED --out FILE`` for
    FILE ``.mp4`` and ``.gif``, each ``repetitions`` times in a subprocess timed whole (Python's start, the
    imports, reading the log, drawing, encoding: what the user waits for).

    Returns {"duration_s", "speed", "repetitions", "mp4" and "gif": {"wall_s" (median [s]), "reps_s", "frames"
    (counted in the file written: ffmpeg's count of the MP4, Pillow's of the GIF), "file" (its suffix: ``.gif``
    when the MP4 fell back), "bytes"}, "flew", "goal"}; the goal (:data:`ANIMATION_GOAL`) is "not measured" but
    for the MP4 of 60 s at 10x.
    """
    import tempfile

    import imageio_ffmpeg
    from PIL import Image

    out: dict = {"duration_s": float(duration_s), "speed": float(speed), "repetitions": int(repetitions)}
    with tempfile.TemporaryDirectory(prefix="bench-animate-") as tmp:
        _say(progress, f"bench: paper_diamond on simplified, {duration_s:g} s, for the animation's log")
        flight = _fly(paper_scenario_path(), plant="simplified", duration_s=duration_s, out_dir=Path(tmp))
        out["flew"] = bool(flight.success)
        for kind in ("mp4", "gif"):
            target = Path(tmp) / f"animation.{kind}"
            command = [sys.executable, "-m", "testbed.cli.main", "animate", str(Path(tmp) / "log.csv")]
            command += ["--speed", f"{speed:g}", "--out", str(target), "--quiet"]
            _say(progress, f"bench: formation animate to {kind.upper()} x {repetitions}")
            times = []
            for _ in range(repetitions):
                t0 = time.perf_counter()
                proc = subprocess.run(command, capture_output=True, text=True, timeout=1800)
                times.append(time.perf_counter() - t0)
                if proc.returncode != 0:
                    tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
                    raise RuntimeError(f"formation animate to {kind.upper()} failed: {tail}")
            written = target if target.exists() else target.with_suffix(".gif")
            if written.suffix == ".mp4":
                frames = imageio_ffmpeg.count_frames_and_secs(str(written))[0]
            else:
                with Image.open(written) as gif:
                    frames = gif.n_frames
            out[kind] = {
                "wall_s": _median(times),
                "reps_s": times,
                "frames": int(frames),
                "file": written.suffix,
                "bytes": written.stat().st_size,
            }
    # judged only on what the goal names: the 60 s flight at 10x, written as MP4
    judged = out["mp4"]["file"] == ".mp4" and (duration_s, speed) == (60.0, 10.0)
    out["goal"] = _judge(ANIMATION_GOAL, out["mp4"]["wall_s"] if judged else None)
    return out


def machine_info() -> dict:
    """CPU count, platform, CPU model, load average and the versions that matter."""
    import jsbsim
    import pandas
    import scipy

    model = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    usable: int | None
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    code: dict[str, str | bool | None] = {"commit": None, "dirty": None}
    try:
        root = Path(__file__).resolve().parents[2]
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        )
        if head.returncode == 0:
            code = {"commit": head.stdout.strip(), "dirty": bool(dirty.stdout.strip())}
    except (OSError, subprocess.SubprocessError):
        pass
    return {
        "cpu_count": os.cpu_count(),
        "cpus_usable": usable,
        "cpu_model": model,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pandas": pandas.__version__,
        "jsbsim": getattr(jsbsim, "__version__", "unknown"),
        "load_average_start": load,
        "code": code,
    }


# ----------------------------------------------------------------------------------------------------------
# the bench
# ----------------------------------------------------------------------------------------------------------


def run_bench(quick: bool, progress: Callable[[str], None] | None = None, plan: BenchPlan | None = None) -> dict:
    """Run the bench (``quick``: :data:`QUICK`, else :data:`FULL`, unless ``plan`` is given).

    ``progress`` receives one line per measurement (e.g. ``lambda s: print(s, file=sys.stderr)``).
    Returns the figures as a JSON-ready dict: machine, quick, plan, paper {jsbsim, simplified},
    scaling [rows], variants, conditions, three_d (:func:`measure_three_d`), assignment {ray_scan, hungarian:
    {str(n): s}}, memory, goals, bench_wall_s.
    """
    from testbed.scenario.loading import load_scenario
    from testbed.studies.formation_generator import generate_formation

    plan = plan or (QUICK if quick else FULL)
    t_start = time.perf_counter()
    results: dict = {"machine": machine_info(), "quick": bool(quick), "plan": asdict(plan)}

    paper = load_scenario(paper_scenario_path())
    _say(progress, "bench: warm-up (one short flight on each plant, not counted)")
    for plant in plant_names():
        _fly(paper, plant=plant, duration_s=0.1, out_dir=None, plots=False)

    results["paper"] = {}
    for plant in plant_names():
        results["paper"][plant] = measure_full_and_floor(
            paper, plant, plan.paper_s, plan.repetitions, progress, label=f"{paper.name} (n = {paper.n})"
        )
    results["paper"]["simplified"]["speedup_vs_jsbsim"] = (
        results["paper"]["jsbsim"]["wall_s"] / results["paper"]["simplified"]["wall_s"]
    )

    scaling = []
    for n, duration, reps in plan.scaling:
        scenario = generate_formation(n, seed=0, duration_s=duration)
        for plant in plant_names():
            scaling.append(
                measure_full_and_floor(scenario, plant, duration, reps, progress, label=f"generated n = {n}")
            )

    results["variants"] = measure_variants(paper, plan.variants_s, plan.variants_repetitions, progress)
    results["conditions"] = measure_conditions(paper, 3 * plan.repetitions, progress)
    results["three_d"] = measure_three_d(plan.three_d_s, plan.three_d_repetitions, progress)
    if plan.campaign_runs:
        results["campaign"] = measure_campaign(plan.campaign_runs, plan.campaign_s, plan.campaign_rounds, progress)

    _say(progress, f"bench: assignment, n = {', '.join(map(str, plan.assignment_n))}")
    results["assignment"] = measure_assignment(plan.assignment_n, plan.assignment_repetitions)

    _say(progress, f"bench: peak memory, n = {plan.memory_n} on jsbsim, {plan.memory_s:g} s in a subprocess")
    memory = measure_memory(plan.memory_n, plan.memory_s)
    results["memory"] = {
        "n": memory["n"],
        "duration_s": memory["duration_s"],
        "peak_mib": memory["peak_mib"],
        "child_self_mib": memory["child_self_mib"],
    }
    memory.update(floor_s=None, floor_reps_s=None, us_per_fdm_step=None, overhead=None, memory_run=True)
    scaling.append(memory)
    results["scaling"] = scaling
    try:
        results["machine"]["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        pass
    results["goals"] = evaluate_goals(results)
    results["bench_wall_s"] = time.perf_counter() - t_start
    return results


def evaluate_goals(results: dict) -> dict:
    """Each of :data:`GOALS`: {what, value, comparison, threshold, met} (short flights in --quick; a goal whose
    part of the bench was not run has value and met None)."""
    jsb = [r for r in results.get("scaling", []) if r["plant"] == "jsbsim"]
    paper = results.get("paper")
    camp = results.get("campaign")
    values = {
        "paper_jsbsim_rtf": paper["jsbsim"]["rtf"] if paper else None,
        "overhead_n4": max(
            [paper["jsbsim"]["overhead"]] + [r["overhead"] for r in jsb if r["n"] == 4 and r["overhead"] is not None]
        )
        if paper
        else None,
        "overhead_n64_up": max(
            [r["overhead"] for r in jsb if r["n"] >= 64 and r["overhead"] is not None], default=None
        ),
        "n256_jsbsim_rtf": min([r["rtf"] for r in jsb if r["n"] == 256], default=None),
        "memory_mib": results["memory"]["peak_mib"] if "memory" in results else None,
        "simplified_speedup": paper["simplified"]["speedup_vs_jsbsim"] if paper else None,
        "ray_scan_1000_s": results["assignment"]["ray_scan"].get("1000") if "assignment" in results else None,
        "variants_ratio": max((v["ratio"] for v in results.get("variants", [])), default=None),
        "conditions_ratio": results["conditions"]["ratio"] if "conditions" in results else None,
        "campaign_speedup": camp["speedup_2_workers"] if camp else None,
        "campaign_scheduling": camp["scheduling_fraction"] if camp else None,
    }
    three_d = results.get("three_d")
    for plant in ("jsbsim", "simplified"):
        like = three_d["pairs"][0]["plants"].get(plant) if three_d else None
        values[f"three_d_ratio_{plant}"] = like["ratio"] if like else None
    return {goal[0]: _judge(goal, values[goal[0]]) for goal in GOALS}


def _judge(goal: tuple[str, str, str, float], value: float | None) -> dict:
    """One goal (key, what, comparison, threshold) against ``value``: {what, value, comparison, threshold, met},
    met None when not measured."""
    _, what, op, limit = goal
    ops = {">=": lambda a, b: a >= b, "<=": lambda a, b: a <= b, "<": lambda a, b: a < b}
    met = None if value is None else bool(ops[op](value, limit))
    return {"what": what, "value": value, "comparison": op, "threshold": limit, "met": met}


def format_goal(g: dict) -> str:
    """A judged goal (:func:`_judge`) as one line."""
    verdict = {True: "met", False: "NOT met", None: "not measured"}[g["met"]]
    return f"  {g['what']}: {_num(g['value'])} {g['comparison']} {g['threshold']:g}: {verdict}"


# ----------------------------------------------------------------------------------------------------------
# the table
# ----------------------------------------------------------------------------------------------------------


def _num(x, fmt: str = ".3g") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, fmt)


def _row(name: str, r: dict) -> str:
    pf = r["us_per_tick_per_follower"]
    return (
        "| "
        + " | ".join(
            [
                name,
                str(r["n"]),
                r["plant"] + (f" ({r['workers']} proc.)" if r.get("workers", 1) > 1 else ""),
                _num(r["duration_s"], "g"),
                str(r["repetitions"]),
                _num(r["wall_s"]),
                _num(r["total_s"]),
                _num(r.get("floor_s")),
                _num(r.get("overhead"), ".2f"),
                _num(r["rtf"], ".3g"),
                _num(r.get("us_per_fdm_step"), ".3g"),
                *(
                    "(in controller)" if p == "plant" and r.get("fused") else _num(pf[p], ".3g")
                    for p in (*PHASES, "other")
                ),
                _num(r.get("peak_mib"), ".0f"),
            ]
        )
        + " |"
        + ("" if r.get("flew", True) else "  (did not fly to the end)")
    )


def format_campaign(camp: dict) -> str:
    """The sweep throughput line (:func:`measure_campaign`)."""
    speedups = ", ".join(f"{x:.2f}" for x in camp["speedups"])
    return (
        f"sweep throughput ({camp['runs']} paper runs of {camp['duration_s']:g} s on jsbsim, medians of "
        f"{len(camp['rounds'])} rounds): serial {_num(camp['serial_runs_per_s'])} runs/s; 1 worker "
        f"{_num(camp['workers_1_runs_per_s'])} runs/s, 2 workers {_num(camp['workers_2_runs_per_s'])} runs/s "
        f"({_num(camp['speedup_2_workers'], '.2f')}x serial; rounds {speedups}); scheduling "
        f"{_num(camp['scheduling_s_per_run'] * 1e3)} ms per run with 1 worker "
        f"({_num(100 * camp['scheduling_fraction'], '.2g')} % of a run)"
    )


def format_table(results: dict) -> str:
    """The bench as one markdown table, with the assignment, memory and machine lines below it."""
    m = results["machine"]
    head = (
        "| scenario | n | plant | sim [s] | reps | loop [s] | total [s] | floor [s] | overhead | rtf "
        "| floor us/step/f | plant | bridge | controller | logging | other | peak MiB |"
    )
    rule = "|" + "---|" * (head.count("|") - 1)
    lines = [
        f"formation bench ({'quick' if results['quick'] else 'full'}): medians of the repetitions; "
        "plant ... other = us per control tick per follower",
        "",
        head,
        rule,
    ]
    paper = results["paper"]
    lines.append(_row("paper_diamond", paper["jsbsim"]))
    lines.append(_row("paper_diamond", paper["simplified"]))
    for r in results["scaling"]:
        lines.append(_row("generated" + (" (memory run)" if r.get("memory_run") else ""), r))
    variants = results.get("variants") or []
    if variants:
        lines += ["", "| variant (paper scenario, simplified) | loop [s] | / paper law | flew |", "|---|---|---|---|"]
        lines += [
            f"| {v['variant']} | {_num(v['wall_s'])} | {_num(v['ratio'], '.2f')} | {'yes' if v['flew'] else 'no'} |"
            for v in variants
        ]
    a = results["assignment"]
    mem = results["memory"]
    sizes = sorted(a["ray_scan"], key=int)
    cond = results.get("conditions")
    if cond:
        lines += [
            "",
            f"real conditions (paper on jsbsim, light turbulence and RTK noise, {cond['pairs']} pairs of "
            f"{cond['pair_s']:g} s flown back to back): loop / still-air loop {_num(cond['ratio'], '.3f')} (median of "
            f"the pairs; loops {_num(cond['wall_s'])} s and {_num(cond['still_air_wall_s'])} s); the field and "
            f"streams built in {_num(cond['build_s'])} s before the loop",
        ]
    if results.get("three_d"):
        lines += format_three_d(results["three_d"])
    if results.get("campaign"):
        lines += ["", format_campaign(results["campaign"])]
    lines += [
        "",
        "loop = the control loop (plant + bridge + controller + logging + other), total = the whole run_scenario call "
        "(also building and trimming the plant, reading the log and the summary); overhead = (loop - floor) / floor; "
        "rtf = simulated s / loop s; floor = JSBSim alone, same FDM steps, inputs held; "
        "(in controller): the plant is integrated inside the compiled controller loop, its time is in controller; "
        "(k proc.): JSBSim stepped by k processes, the plant column is the wall time of the parallel step.",
        f"paper: jsbsim loop / simplified loop = {paper['simplified']['speedup_vs_jsbsim']:.3g}; "
        f"rtf_total jsbsim {paper['jsbsim']['rtf_total']:.3g}, simplified {paper['simplified']['rtf_total']:.3g}",
        "assignment [s]: "
        + "; ".join(f"n = {k}: ray_scan {a['ray_scan'][k]:.3g}, hungarian {a['hungarian'][k]:.3g}" for k in sizes),
        f"memory: n = {mem['n']} on jsbsim, {mem['duration_s']:g} s, peak RSS {mem['peak_mib']:.0f} MiB "
        "(subprocess, getrusage RUSAGE_CHILDREN)",
        f"machine: {m['cpu_model'] or m['machine']}, {m['cpu_count']} CPUs ({m['cpus_usable']} usable), "
        f"{m['platform']}; Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, pandas {m['pandas']}, "
        f"jsbsim {m['jsbsim']}; load average {m.get('load_average_start')} -> {m.get('load_average_end')}",
        f"code: {(m.get('code') or {}).get('commit') or 'unknown'}"
        + (" with uncommitted changes" if (m.get("code") or {}).get("dirty") else ""),
        f"bench wall time {results['bench_wall_s']:.0f} s",
    ]
    goals = results.get("goals")
    if goals:
        lines += [
            "",
            "goals"
            + (" (judged on the full bench; these are --quick's short flights)" if results["quick"] else "")
            + ":",
        ]
        lines += [format_goal(g) for g in goals.values()]
    return "\n".join(lines)


def format_animation(results: dict) -> str:
    """``formation bench --animate``'s figures (:func:`measure_animation` and ``machine``) and its goal."""
    a, m = results["animation"], results["machine"]
    lines = [
        f"formation bench --animate: formation animate of paper_diamond ({a['duration_s']:g} s on the simplified "
        f"plant) at {a['speed']:g}x, the whole command in a subprocess, median of {a['repetitions']}",
        "",
        "| output | render time [s] | repetitions [s] | frames (in the file) | file | size [kB] |",
        "|---|---|---|---|---|---|",
    ]
    for kind in ("mp4", "gif"):
        r = a[kind]
        reps = ", ".join(f"{t:.1f}" for t in r["reps_s"])
        row = [kind.upper(), f"{r['wall_s']:.1f}", reps, str(r["frames"]), r["file"], f"{r['bytes'] / 1e3:.0f}"]
        lines.append("| " + " | ".join(row) + " |")
    lines += [
        "",
        f"machine: {m['cpu_model'] or m['machine']}, {m['cpu_count']} CPUs ({m['cpus_usable']} usable), "
        f"load average {m.get('load_average_start')}; code: {(m.get('code') or {}).get('commit') or 'unknown'}"
        + (" with uncommitted changes" if (m.get("code") or {}).get("dirty") else ""),
        "",
        "goal:" + ("" if a["flew"] else " (the flight did not reach its end)"),
        format_goal(a["goal"]),
    ]
    return "\n".join(lines)


def write_json(results: dict, path: str | os.PathLike) -> None:
    """``results`` as indented JSON (NaN refused: every figure must be a number or null)."""
    Path(path).write_text(json.dumps(results, indent=2, allow_nan=False) + "\n", encoding="utf-8")
