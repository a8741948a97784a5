"""A sweep's runs on dask.distributed, their rows on disk as they finish, and the results table
(``formation sweep``, docs/campaigns.md).

Where things go, under the sweep's folder ``DIR``::

    DIR/runs/<key>/row.json                 the run's row (written by the client when the run is back)
    DIR/runs/<key>/scenario.resolved.yaml   its resolved scenario (``formation run`` on it flies the same run)
    DIR/runs/<key>/log.csv                  its log, when logs are asked for
    DIR/results.parquet, DIR/results.csv    one row per run, in run order
    DIR/sweep.json                          the sweep's name: ``--resume`` refuses another sweep's folder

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
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

from controller.errors import ConfigError
from testbed.campaigns.scheduler import CONNECT_S, SchedulerAddress
from testbed.campaigns.sweep_file import RunSpec
from testbed.files.reading import printable
from testbed.files.writing import (
    OutputError,
    json_safe,
    output_error,
    prepare_output_dir,
    remove_output,
    write_json_atomic,
    write_text_atomic,
)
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
            out[name] = json.dumps(json_safe(value), separators=(",", ":"), allow_nan=False)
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
    return json_safe(row)  # NaN (a link statistic with no loss) as None: what the row's JSON file holds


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


IDENTITY_FILE = "sweep.json"
"""The sweep's identity in its folder (``{"name": ...}``): ``--resume`` refuses a folder of another sweep."""
RESULT_FILES = ("results.parquet", "results.csv")


@dataclass(frozen=True)
class Damaged:
    """A run's row on disk that cannot be trusted (torn, not a mapping, another run's): it is flown again."""

    path: Path
    reason: str

    def line(self) -> str:
        return f"{printable(self.path)}: {self.reason}; the run is flown again"


class SweepStore:
    """The sweep folder (module docstring).  ``name``: the sweep's identity, written to :data:`IDENTITY_FILE`;
    with ``resume`` a folder that holds another sweep's (or rows without an identity) is refused."""

    def __init__(self, folder: Path | str, resume: bool, name: str | None = None) -> None:
        self.folder = prepare_output_dir(folder, "--out")
        self.runs_dir = self.folder / "runs"
        self.damaged: list[Damaged] = []
        for result in RESULT_FILES:  # never replace or remove what the sweep did not write
            target = self.folder / result
            if os.path.lexists(target) and not (target.is_file() and not target.is_symlink()):
                kind = "a folder" if target.is_dir() else "not a regular file"
                raise OutputError(
                    f"{printable(target)}: is {kind}, where the sweep writes its results table; move it away"
                )
        if resume and name is not None:
            self._check_identity(name)
        if not resume:
            for entry in ("runs", *RESULT_FILES, IDENTITY_FILE):
                remove_output(self.folder / entry, "remove the earlier sweep's file")
        try:
            self.runs_dir.mkdir(exist_ok=True)
        except OSError as exc:
            raise output_error(exc, self.runs_dir, "create") from None
        if name is not None:
            write_json_atomic(self.folder / IDENTITY_FILE, {"name": name})

    def _check_identity(self, name: str) -> None:
        path = self.folder / IDENTITY_FILE
        try:
            stored = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            if self.runs_dir.is_dir() and any(self.runs_dir.iterdir()):
                raise ConfigError(
                    f"--out = {str(self.folder)!r}: holds runs but no {IDENTITY_FILE} saying which sweep's: "
                    "--resume cannot tell it is this sweep's folder (fly it afresh without --resume)"
                ) from None
            return
        except (OSError, ValueError) as exc:
            raise ConfigError(
                f"--out = {str(self.folder)!r}: its {IDENTITY_FILE} cannot be read ({exc}): --resume cannot tell "
                "whose sweep it holds"
            ) from None
        other = stored.get("name") if isinstance(stored, dict) else None
        if other != name:
            raise ConfigError(
                f"--out = {str(self.folder)!r}: holds the sweep {other!r}, not {name!r}: --resume would mix two "
                "sweeps (give another --out, or fly afresh without --resume)"
            )

    def row_path(self, run_id: str) -> Path:
        return self.runs_dir / run_id / "row.json"

    def done(self, run_id: str) -> bool:
        return self.row_path(run_id).is_file()

    def check_rows(self, runs: Iterable[RunSpec]) -> list[Damaged]:
        """Check the row on disk of each of ``runs``: one that is torn, not a mapping, another run's, a folder,
        or has no known status is removed (the run is then flown again) and listed in the result."""
        damaged = []
        for run in runs:
            path = self.row_path(run.run_id)
            if not os.path.lexists(path):
                continue
            reason = self._damage(path, run.run_id)
            if reason is not None:
                remove_output(path, "remove a damaged row")
                damaged.append(Damaged(path, reason))
        self.damaged += damaged
        return damaged

    @staticmethod
    def _damage(path: Path, run_id: str) -> str | None:
        if not path.is_file():
            return "is not a file"
        try:
            row = json.loads(path.read_text(encoding="utf-8"))
        except UnicodeDecodeError:
            return "is not UTF-8 text"
        except ValueError as exc:
            return f"is not whole JSON ({exc})"
        except OSError as exc:
            return f"cannot be read ({exc.strerror or exc})"
        if not isinstance(row, dict):
            return f"holds {type(row).__name__}, not a row (a mapping)"
        if row.get("run_id") != run_id:
            return f"is the row of run_id {row.get('run_id')!r}, not of {run_id!r}"
        if row.get("status") not in STATUSES:
            return f"has status {row.get('status')!r}, not one of {', '.join(STATUSES)}"
        return None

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
            _write_bytes_atomic(folder / "log.csv", log)
        write_json_atomic(self.row_path(run.run_id), row)

    def read(self, run_id: str) -> dict:
        return json.loads(self.row_path(run_id).read_text(encoding="utf-8"))


def _write_bytes_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    except BaseException as exc:  # a full disk or an interruption: no temporary file stays
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError):
            raise output_error(exc, path, "write") from None
        raise


def results_table(rows: list[dict]):
    """The rows as a polars DataFrame, columns in first-seen order (a column a row lacks is null there)."""
    import polars as pl

    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    return pl.from_dicts([{c: row.get(c) for c in columns} for row in rows], infer_schema_length=None, strict=False)


def write_results(store: SweepStore, rows: list[dict]) -> None:
    """``results.parquet`` and ``results.csv`` of ``rows``, each whole or not at all (a temporary file, removed
    whatever stops the write, then a rename).  No rows, no table: the old files are removed (an empty table has
    no columns to read back)."""
    if not rows:
        for name in RESULT_FILES:
            remove_output(store.folder / name, "remove the earlier results table")
        return
    table = results_table(rows)
    written: list[tuple[Path, Path]] = []
    name = RESULT_FILES[0]
    try:  # both files in full beside their targets first, then both renamed: never one table without the other
        for name, write in zip(RESULT_FILES, (table.write_parquet, table.write_csv)):
            tmp = store.folder / f".{name}.tmp-{os.getpid()}"
            written.append((tmp, store.folder / name))
            write(tmp)
        for tmp, target in written:
            os.replace(tmp, target)
    except BaseException as exc:
        for tmp, _ in written:
            with contextlib.suppress(OSError):
                tmp.unlink()
        if isinstance(exc, OSError):
            raise output_error(exc, store.folder / name, "write") from None
        if isinstance(exc, Exception) and "os error" in str(exc).lower():  # polars' own wrapper of an I/O error
            raise OutputError(f"{printable(store.folder / name)}: cannot write: {exc}") from None
        raise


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


def _client(address: SchedulerAddress | None, workers: int):
    """A dask Client on ``address`` or on a new LocalCluster of ``workers`` processes (one thread each)."""
    import logging

    import dask
    from distributed import Client, LocalCluster

    dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES})
    if address is not None:
        return _remote_client(address), None
    dask.config.set(QUIET_WORKERS)  # the spawned workers take the client's settings
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        # No dashboard, and the scheduler's own HTTP routes on a free port: on the default 8787, taken by any other
        # cluster on the host, it warns on stderr ("Port 8787 is already in use").
        scheduler_kwargs={"dashboard_address": ":0"},
        # Only critical worker logs: a worker that loses the scheduler (a Ctrl-C closes it) logs a traceback at
        # ERROR, and what a run does is its row anyway (a killed worker's run is flown again or is `crashed`).
        silence_logs=logging.CRITICAL,
    )
    return Client(cluster), cluster


def _remote_client(address: SchedulerAddress):
    """A Client on ``address`` within :data:`CONNECT_S`, else one :class:`ConfigError` line.  The client starts in
    a thread of its own: against a listener that accepts and never answers, dask's own ``timeout`` does not end
    the wait (distributed 2025), so the thread is left behind (a daemon) and the sweep refused."""
    import threading

    from distributed import Client

    box: dict[str, Any] = {}

    def connect() -> None:
        try:
            box["client"] = Client(address.text, timeout=f"{CONNECT_S:g}s")
        except Exception as exc:  # noqa: BLE001  (reported below as the one line)
            box["error"] = exc

    thread = threading.Thread(target=connect, name="formation-sweep-connect", daemon=True)
    thread.start()
    thread.join(CONNECT_S + 1.0)
    if "client" in box:
        return box["client"]
    error = box.get("error")
    reason = f"{type(error).__name__}: {error}" if error is not None else "no handshake"
    raise ConfigError(
        f"{address.what} = {address.text!r}: no dask scheduler answered there within {CONNECT_S:g} s ({reason})"
    )


@contextlib.contextmanager
def signals_held() -> Iterator[list[int]]:
    """Within the block SIGINT and SIGTERM are noted (in the list yielded), not raised: the cleanup after an
    interruption (closing the cluster, writing the table) is short and must not be cut by a second Ctrl-C.  A
    signal the process ignores stays ignored; a no-op outside the main thread."""
    import signal
    import threading

    got: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield got
        return
    previous = {}
    for signum in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(signum) is not signal.SIG_IGN:
            previous[signum] = signal.signal(signum, lambda n, frame: got.append(n))
    try:
        yield got
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _close(client, cluster, futures: list) -> None:
    """Cancel what is left and close the client and the local cluster; nothing said (the workers' logs are off)."""
    import logging

    quiet = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
    levels = [lg.level for lg in quiet]
    for lg in quiet:  # a scheduler closed under its tasks logs their loss, which the rows on disk already say
        lg.setLevel(logging.CRITICAL)
    try:
        if client is not None:
            with contextlib.suppress(Exception):
                client.cancel(futures)
            with contextlib.suppress(Exception):
                client.close(timeout=10)
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close(timeout=10)
    finally:
        for lg, level in zip(quiet, levels):
            lg.setLevel(level)


def run_campaign(
    runs: list[RunSpec],
    store: SweepStore,
    logs: bool,
    scheduler: SchedulerAddress | str | None = None,
    workers: int = 2,
    progress: Callable[[int, int, int], None] | None = None,
    on_damaged: Callable[[Damaged], None] | None = None,
) -> CampaignOutcome:
    """Fly every run of ``runs`` whose row is not in ``store`` on dask, writing each row as it comes back, then
    the results table.  A row on disk that is damaged (:meth:`SweepStore.check_rows`) is removed, given to
    ``on_damaged`` and flown again.  ``progress(done, failed, total)`` after each row.  An interruption (SIGINT,
    SIGTERM) at any moment stops the sweep: the rows back so far are kept, and the table holds them (no table
    when there are none)."""
    from testbed.campaigns.scheduler import scheduler_address
    from testbed.flight.interrupts import signal_of

    address = scheduler_address(scheduler) if isinstance(scheduler, str) else scheduler
    t0 = time.perf_counter()
    runs_wall = 0.0
    interrupted: int | None = None
    client = cluster = None
    futures: list = []
    skipped = done = 0
    try:
        for damaged in store.check_rows(runs):
            if on_damaged:
                on_damaged(damaged)
        pending = [r for r in runs if not store.done(r.run_id)]
        skipped = len(runs) - len(pending)
        done, failed = skipped, 0
        if progress:
            progress(done, failed, len(runs))
        to_fly = [r for r in pending if r.error is None]
        for run in pending:
            if run.error is not None:  # a refused scenario is its row at once, nothing to fly
                store.write(run, fly_run(run, logs)["row"], None)
                done, failed = done + 1, failed + 1
        if to_fly:
            from distributed import as_completed

            client, cluster = _client(address, workers)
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
        interrupted = signal_of(exc)
    finally:
        with signals_held() as held:
            _close(client, cluster, futures)
    if held and interrupted is None:
        interrupted = held[0]
    with signals_held() as held:
        rows = [store.read(r.run_id) for r in runs if store.done(r.run_id)]
        write_results(store, rows)
    if held and interrupted is None:
        interrupted = held[0]
    flown = len(rows) - skipped
    return CampaignOutcome(rows, flown, skipped, time.perf_counter() - t0, interrupted, runs_wall)


def estimate_wall_s(first: RunSpec | None, flight_s: float, seeds: int, workers: int) -> tuple[float, str]:
    """An estimate of a sweep's wall time [s]: ``first`` (:func:`testbed.campaigns.sweep_file.first_run`) is
    flown here in full after a warm-up, and every run is assumed to cost that in proportion to its duration
    (``flight_s`` the flight time of one seed over every cell, :attr:`Sweep.flight_s`; ``seeds`` of those),
    shared by ``workers``.  Whatever a cell's plant or disturbances: they can cost more or less.  Nothing else
    is planned or flown, so the estimate costs the same for any number of runs."""
    if first is None:
        return 0.0, "none of the first runs can fly"
    assert first.plan is not None
    warm_up(warm_up_runs([first]))
    t = time.perf_counter()
    fly_run(first, logs=False)
    cost = time.perf_counter() - t
    total = seeds * cost * flight_s / first.plan.scenario.duration_s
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
