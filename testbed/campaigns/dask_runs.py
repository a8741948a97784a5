"""A sweep's runs on dask.distributed, their rows on disk as they finish, and the results table
(``formation sweep``, docs/campaigns.md).

Where things go, under the sweep's folder ``DIR``::

    DIR/runs/<key>/row.json                 the run's row (written by the client when the run is back)
    DIR/runs/<key>/scenario.resolved.yaml   its resolved scenario (``formation run`` on it flies the same run)
    DIR/runs/<key>/log.csv                  its log, when logs are asked for
    DIR/results.parquet, DIR/results.csv    one row per run, in run order

``<key>`` is :func:`testbed.campaigns.sweep_file.run_key`, a hash of the plant and the resolved scenario, so
``--resume``
skips every run whose row is on disk and flies the rest.  A row is written whole or not at all (a rename), so a
sweep stopped at any moment keeps every row that had come back.

Workers: a LocalCluster of processes with one thread each by default (JSBSim holds the GIL), or the cluster of
``--scheduler`` (``DASK_SCHEDULER_ADDRESS``).  Each worker flies a short flight of every kind of run before its
first task (:class:`WarmUp`), under a lock file per host, so that no two processes compile into numba's cache at
once; a worker that dies has its task run again elsewhere (the scheduler's ``allowed-failures``, 3); a task whose
workers die more often than that becomes a row with status ``crashed``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import os
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

from testbed.campaigns.sweep_file import RunSpec
from testbed.files.writing import output_error, prepare_output_dir, remove_output, write_json_atomic, write_text_atomic
from testbed.plan.flight_plan import replan

__all__ = [
    "STATUSES",
    "VARYING_COLUMNS",
    "SweepStore",
    "fly_run",
    "run_campaign",
    "CampaignOutcome",
    "results_table",
]

STATUSES = ("ok", "diverged", "invalid", "error", "crashed")
"""A row's ``status``: flew to the end; stopped by the envelope (``reason`` says when and why); its scenario
was refused (the draws made it invalid, or no trim); the run raised (a bug: ``reason`` has the exception);
its workers died more often than the scheduler allows."""
VARYING_COLUMNS = ("wall_s", "worker", "wall_time_s")
"""The only columns that differ between two sweeps of the same runs: where and how fast each ran."""
WARM_UP_S = 0.05
"""The warm-up flights' duration [s]: a few ticks compile (or load) every kernel a run of that kind uses."""
ALLOWED_FAILURES = 3
QUIET_WORKERS = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "10s",
    "distributed.worker.memory.monitor-interval": "10s",
}
"""The local workers' dask settings: no statistical profiler (it samples every thread's stack every 10 ms, each
time taking the GIL from the flight, which holds it through JSBSim's steps) and the event loop's and monitors'
wake-ups once a second instead of every 20-500 ms.  Nothing here is seen without a dashboard.  ``formation bench
--campaign`` prints the effect as its 1-worker runs per second against the serial ones (docs/campaigns.md)."""


def _flatten(summary: dict, prefix: str = "") -> dict[str, Any]:
    """A summary as flat columns: nested mappings joined by '.', lists as compact JSON text."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        elif isinstance(value, (list, tuple)):
            out[name] = json.dumps(value, separators=(",", ":"))
        else:
            out[name] = value
    return out


def _spec_columns(run: RunSpec) -> dict[str, Any]:
    return {
        "run": run.index,
        "run_id": run.run_id,
        "cell": run.cell,
        "seed": run.seed,
        "plant": run.plant,
        **{k: v for k, v in run.values.items() if k != "plant"},
        **run.drawn,
    }


def _row(run: RunSpec, status: str, reason: str, summary: Mapping[str, Any] | None, wall_s: float, worker: str) -> dict:
    row = {**_spec_columns(run), "status": status, "reason": reason}
    for key, value in _flatten(dict(summary or {})).items():
        if key not in row:
            row[key] = value
        elif row[key] != value:  # the summary repeats the run's seed and plant; anything else is kept beside
            row[f"summary.{key}"] = value
    row["wall_s"] = wall_s
    row["worker"] = worker
    return row


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().name)
    except (ImportError, ValueError):
        return "local"


def fly_run(run: RunSpec, logs: bool) -> dict[str, Any]:
    """Fly one run where this is called (a worker): ``{"row": ..., "log": bytes or None}``.  Never raises for
    what a run does (divergence, a refused scenario, an exception: each is a row); only an interruption of
    the flight propagates, so that an interrupted run is flown again rather than recorded."""
    from controller.errors import ConfigError
    from testbed.flight.run import fly_plan

    t0 = time.perf_counter()
    worker = _worker_name()
    if run.error is not None:
        return {"row": _row(run, "invalid", run.error, None, 0.0, worker), "log": None}
    tmp = tempfile.TemporaryDirectory(prefix="formation-sweep-") if logs else None
    try:
        with contextlib.redirect_stderr(io.StringIO()):  # the pre-flight's notes are in the summary
            result = fly_plan(
                run.plan,
                run.plant,
                out_dir=None if tmp is None else tmp.name,
                plots=False,
                workers=1,
                log_file=tmp is not None,
            )
        if result.interrupted is not None:
            raise KeyboardInterrupt("the run was interrupted")
        status = "ok" if result.success else "diverged"
        row = _row(
            run, status, "" if result.success else result.message, result.summary, time.perf_counter() - t0, worker
        )
        log = (Path(tmp.name) / "log.csv").read_bytes() if tmp is not None else None
        return {"row": row, "log": log}
    except ConfigError as exc:
        return {"row": _row(run, "invalid", str(exc), None, time.perf_counter() - t0, worker), "log": None}
    except Exception as exc:  # noqa: BLE001  (a bug in one run is that run's row, not the end of the sweep)
        reason = f"{type(exc).__name__}: {exc}"
        return {"row": _row(run, "error", reason, None, time.perf_counter() - t0, worker), "log": None}
    finally:
        if tmp is not None:
            tmp.cleanup()


def warm_up_runs(runs: Iterable[RunSpec]) -> list[RunSpec]:
    """One short run of each kind among ``runs``: each plant with each combination of disturbance parts and
    controller variants (what selects compiled code), :data:`WARM_UP_S` long."""
    kinds: dict[tuple, RunSpec] = {}
    for run in runs:
        if run.plan is None:
            continue
        s = run.plan.scenario
        d, c = s.disturbances, s.controller
        key = (
            run.plant,
            d.wind is not None,
            d.measured,
            d.links is not None,
            bool(d.faults),
            d.jsbsim_turbulence is not None,
            c.position_law,
            repr(c.velocity.thrust),
            repr(c.flight_path.elevator),
        )
        if key not in kinds:
            short = replan(run.plan, "warm-up", duration_s=WARM_UP_S)
            kinds[key] = dataclasses.replace(run, plan=short)
    return list(kinds.values())


def warm_up(runs: list[RunSpec], lock_dir: str | None = None) -> None:
    """Fly ``runs`` (:func:`warm_up_runs`) here, holding a lock file per host so that one process at a time
    compiles into numba's cache (concurrent compilation into one cache is a known numba hazard); a process that
    waited finds the cache filled and only loads it."""
    import fcntl

    lock = Path(lock_dir or tempfile.gettempdir()) / "formation-testbed-numba-warm-up.lock"
    with open(lock, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            for run in runs:
                fly_run(run, logs=False)
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


class WarmUp(WorkerPlugin):
    """A dask worker plugin: :func:`warm_up` before the worker's first task (also on a restarted worker).
    Runs in a thread, so the worker keeps answering the scheduler while it compiles."""

    name = "formation-warm-up"

    def __init__(self, runs: list[RunSpec]) -> None:
        self.runs = runs

    async def setup(self, worker) -> None:
        import asyncio

        await asyncio.get_running_loop().run_in_executor(None, warm_up, self.runs)


class SweepStore:
    """The sweep folder (module docstring)."""

    def __init__(self, folder: Path | str, resume: bool) -> None:
        self.folder = prepare_output_dir(folder, "--out")
        self.runs_dir = self.folder / "runs"
        if not resume:
            for name in ("runs", "results.parquet", "results.csv"):
                remove_output(self.folder / name, "remove the earlier sweep's file")
        try:
            self.runs_dir.mkdir(exist_ok=True)
        except OSError as exc:
            raise output_error(exc, self.runs_dir, "create") from None

    def row_path(self, run_id: str) -> Path:
        return self.runs_dir / run_id / "row.json"

    def done(self, run_id: str) -> bool:
        return self.row_path(run_id).is_file()

    def write(self, run: RunSpec, row: dict, log: bytes | None) -> None:
        """The run's files, its row last (a run counts as done once its row is there)."""
        folder = self.runs_dir / run.run_id
        try:
            folder.mkdir(exist_ok=True)
        except OSError as exc:
            raise output_error(exc, folder, "create") from None
        if run.scenario_yaml:
            write_text_atomic(folder / "scenario.resolved.yaml", run.scenario_yaml)
        if log is not None:
            tmp = folder / ".log.csv.tmp"
            try:
                tmp.write_bytes(log)
                os.replace(tmp, folder / "log.csv")
            except OSError as exc:
                raise output_error(exc, folder / "log.csv", "write") from None
        write_json_atomic(self.row_path(run.run_id), row)

    def read(self, run_id: str) -> dict:
        return json.loads(self.row_path(run_id).read_text(encoding="utf-8"))


def results_table(rows: list[dict]):
    """The rows as a polars DataFrame, columns in first-seen order (a column a row lacks is null there)."""
    import polars as pl

    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    return pl.from_dicts([{c: row.get(c) for c in columns} for row in rows], infer_schema_length=None, strict=False)


def write_results(store: SweepStore, rows: list[dict]) -> None:
    table = results_table(rows)
    for name, write in (("results.parquet", table.write_parquet), ("results.csv", table.write_csv)):
        tmp = store.folder / f".{name}.tmp"
        try:
            write(tmp)
            os.replace(tmp, store.folder / name)
        except OSError as exc:
            raise output_error(exc, store.folder / name, "write") from None


@dataclass
class CampaignOutcome:
    """What a sweep did: every run's row in run order (only those done, if it was interrupted), how many
    were flown now and how many were already on disk, the wall time, and the signal that stopped it."""

    rows: list[dict]
    flown: int
    skipped: int
    wall_s: float
    interrupted: int | None = None
    runs_wall_s: float = 0.0
    """From the first run handed to the workers (after they were started and warmed up) to the last row back."""


def _client(scheduler: str | None, workers: int):
    """A dask Client on ``scheduler`` or on a new LocalCluster of ``workers`` processes (one thread each)."""
    import logging

    import dask
    from distributed import Client, LocalCluster

    dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES})
    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if address:
        return Client(address, timeout="20s"), None
    dask.config.set(QUIET_WORKERS)  # the spawned workers take the client's settings
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        # Only critical worker logs: a worker that loses the scheduler (a Ctrl-C closes it) logs a traceback at
        # ERROR, and what a run does is its row anyway (a killed worker's run is flown again or is `crashed`).
        silence_logs=logging.CRITICAL,
    )
    return Client(cluster), cluster


def run_campaign(
    runs: list[RunSpec],
    store: SweepStore,
    logs: bool,
    scheduler: str | None = None,
    workers: int = 2,
    progress: Callable[[int, int, int], None] | None = None,
) -> CampaignOutcome:
    """Fly every run of ``runs`` whose row is not in ``store`` on dask, writing each row as it comes back, then
    the results table.  ``progress(done, failed, total)`` after each row.  An interruption (SIGINT, SIGTERM)
    stops the sweep: the rows back so far are kept, and the table holds them."""
    from distributed import as_completed

    t0 = time.perf_counter()
    runs_wall = 0.0
    pending = [r for r in runs if not store.done(r.run_id)]
    skipped = len(runs) - len(pending)
    done, failed = skipped, 0
    interrupted: int | None = None
    if progress:
        progress(done, failed, len(runs))
    to_fly = [r for r in pending if r.error is None]
    for run in pending:
        if run.error is not None:  # a refused scenario is its row at once, nothing to fly
            store.write(run, fly_run(run, logs)["row"], None)
            done, failed = done + 1, failed + 1
    if to_fly:
        client, cluster = _client(scheduler, workers)
        futures: list = []
        try:
            client.register_plugin(WarmUp(warm_up_runs(to_fly)), name=WarmUp.name)
            by_key = {}
            t_runs = time.perf_counter()
            for run in to_fly:
                f = client.submit(fly_run, run, logs, key=f"run-{run.index}-{run.run_id}", pure=False)
                by_key[f.key] = run
                futures.append(f)
            for future in as_completed(futures):
                run = by_key[future.key]
                try:
                    out = future.result()
                except Exception as exc:  # noqa: BLE001  (KilledWorker and the like: the run's row says so)
                    out = {"row": _row(run, "crashed", f"{type(exc).__name__}: {exc}", None, 0.0, ""), "log": None}
                store.write(run, out["row"], out["log"])
                done += 1
                failed += out["row"]["status"] != "ok"
                if progress:
                    progress(done, failed, len(runs))
            runs_wall = time.perf_counter() - t_runs
        except KeyboardInterrupt as exc:
            from testbed.flight.interrupts import signal_of

            interrupted = signal_of(exc)
        finally:
            with contextlib.suppress(Exception):
                client.cancel(futures)
            with contextlib.suppress(Exception):
                client.close()
            if cluster is not None:
                with contextlib.suppress(Exception):
                    cluster.close()
    rows = [store.read(r.run_id) for r in runs if store.done(r.run_id)]
    write_results(store, rows)
    flown = len(runs) - skipped if interrupted is None else done - skipped
    return CampaignOutcome(rows, flown, skipped, time.perf_counter() - t0, interrupted, runs_wall)


def estimate_wall_s(firsts: list[RunSpec], seeds: int, workers: int) -> tuple[float, str]:
    """An estimate of a sweep's wall time [s] from the first run of each cell (``firsts``), each cell having
    ``seeds`` runs shared by ``workers``, and how it was made: the first flyable run is flown here in full after
    a warm-up, and every run is assumed to cost that in proportion to its duration (whatever its cell's plant
    or disturbances: they can cost more or less)."""
    flyable = [r for r in firsts if r.plan is not None]
    if not flyable:
        return 0.0, "no run can fly"
    first = flyable[0]
    warm_up(warm_up_runs([first]))
    t = time.perf_counter()
    fly_run(first, logs=False)
    cost = time.perf_counter() - t
    total = seeds * sum(cost * r.plan.scenario.duration_s / first.plan.scenario.duration_s for r in flyable)
    how = f"run {first.index} flown here in {cost:.2f} s on {first.plant}, the others scaled by their duration"
    return total / max(1, workers), how


def format_duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    if seconds < 10:
        return f"{seconds:.1f} s"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"
