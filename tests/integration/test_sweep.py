"""``formation sweep`` on dask: the same table with 1 or 2 workers, logs byte for byte those of
``formation run``, a worker killed mid-sweep, and an interrupted sweep resumed.

The reference is the same runs flown one after the other in this process (no dask): every sweep's table must
equal it in every column but :data:`testbed.campaigns.dask_runs.VARYING_COLUMNS` (where and how fast each run went).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import polars as pl
import pytest

from testbed.campaigns.dask_runs import VARYING_COLUMNS, SweepStore, fly_run, results_table, run_campaign
from testbed.campaigns.sweep_file import expand, load_sweep
from testbed.cli.main import main

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
SWEEP = f"""name: small
base: {(ROOT / "scenarios" / "paper_diamond.yaml").as_posix()}
plant: jsbsim
seeds: 3
set: {{duration_s: 5.0}}
grid:
  controller.position_law: [paper, backstepping]
random:
  - {{field: "followers[*].position_m", uniform: [-1.0, 1.0], add: true}}
"""


def _comparable(table: pl.DataFrame) -> pl.DataFrame:
    return table.drop([c for c in VARYING_COLUMNS if c in table.columns])


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep") / "small.yaml"
    path.write_text(SWEEP)
    return path


@pytest.fixture(scope="module")
def reference(sweep_file) -> pl.DataFrame:
    """The runs flown here one after the other."""
    runs = expand(load_sweep(sweep_file))
    table = results_table([fly_run(run, logs=False)["row"] for run in runs])
    assert table.height == 6 and set(table["status"]) == {"ok"}
    return _comparable(table)


def _table(folder: Path) -> pl.DataFrame:
    parquet = pl.read_parquet(folder / "results.parquet")
    csv = pl.read_csv(folder / "results.csv", infer_schema_length=None)
    assert parquet.columns == csv.columns and parquet.height == csv.height
    return _comparable(parquet)


def test_one_and_two_workers_give_the_table_and_the_logs_of_formation_run(sweep_file, reference, tmp_path, capsys):
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        assert main(["sweep", str(sweep_file), "--out", str(out), "--workers", str(workers), "--logs"]) == 0
        assert _table(out).equals(reference), f"{workers} worker(s)"
        assert (out / "report.md").is_file() and (out / "figures" / "min_separation_m.png").is_file()
    assert "6 of 6 runs in the table (ok 6)" in capsys.readouterr().out
    for run_id in sorted(reference["run_id"])[:2]:  # two runs against `formation run` of their resolved scenario
        one = tmp_path / "w1" / "runs" / run_id
        two = tmp_path / "w2" / "runs" / run_id
        alone = tmp_path / "alone" / run_id
        resolved = one / "scenario.resolved.yaml"
        assert main(["run", str(resolved), "--plant", "jsbsim", "--out", str(alone), "--no-plots", "--quiet"]) == 0
        assert (one / "log.csv").read_bytes() == (alone / "log.csv").read_bytes() == (two / "log.csv").read_bytes()
        assert resolved.read_text() == (alone / "scenario.resolved.yaml").read_text()


def test_a_worker_killed_mid_sweep_loses_no_row(sweep_file, reference, tmp_path):
    """Two workers of a cluster of the test's own (the sweep reaches it through ``scheduler``); once a row is
    back, the worker the scheduler says is flying a run is killed (SIGKILL).  Its nanny starts a new worker,
    the run is flown again, and the table is the reference."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            store = SweepStore(tmp_path / "killed", resume=False)
            runs = expand(load_sweep(sweep_file))
            done: dict = {}
            thread = threading.Thread(
                target=lambda: done.update(
                    outcome=run_campaign(runs, store, logs=False, scheduler=cluster.scheduler_address)
                )
            )
            thread.start()
            killed = None
            deadline = time.monotonic() + 120.0
            while killed is None and thread.is_alive() and time.monotonic() < deadline:
                rows = list(store.runs_dir.glob("*/row.json"))
                busy = [w for w, keys in client.processing().items() if keys] if rows else []
                if busy:
                    pids = client.run(os.getpid, workers=[busy[0]])
                    killed = pids[busy[0]]
                    os.kill(killed, signal.SIGKILL)
                time.sleep(0.01)
            thread.join(timeout=300.0)
            assert killed is not None, "no worker was caught flying a run"
            assert not thread.is_alive()
    outcome = done["outcome"]
    assert len(outcome.rows) == 6 and outcome.interrupted is None
    assert _table(store.folder).equals(reference)


def test_an_interrupted_sweep_resumes_to_the_same_table(sweep_file, reference, tmp_path):
    out = tmp_path / "interrupted"
    command = [sys.executable, "-m", "testbed.cli.main", "sweep", str(sweep_file), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list((out / "runs").glob("*/row.json"))) >= 2:
            proc.send_signal(signal.SIGINT)
            break
        time.sleep(0.01)
    _, err = proc.communicate(timeout=120.0)
    assert proc.returncode == 130, err
    assert "--resume" in err and "Traceback" not in err
    kept = len(list((out / "runs").glob("*/row.json")))
    assert 2 <= kept < 6
    assert pl.read_parquet(out / "results.parquet").height == kept  # the table of what was done
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"flew {6 - kept}, {kept} already done" in resumed.stdout
    assert _table(out).equals(reference)


TINY = f"""name: tiny
base: {(ROOT / "scenarios" / "paper_diamond.yaml").as_posix()}
plant: simplified
seeds: 3
set: {{duration_s: 5.0}}
grid:
  controller.position_law: [paper, backstepping]
random:
  - {{field: "followers[*].position_m", uniform: [-0.5, 0.5], add: true}}
"""


@pytest.fixture
def port_8787_taken():
    """Port 8787 (dask's default for the scheduler's HTTP routes) held, as another cluster on the host would: the
    sweep must not warn about it on stderr.  If something holds it already, so much the better."""
    import socket

    s = socket.socket()
    try:
        s.bind(("0.0.0.0", 8787))
        s.listen()
    except OSError:
        pass
    yield
    s.close()


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> tuple[Path, pl.DataFrame]:
    """Six 5 s runs on the simplified plant, and their table flown here one after the other (the reference)."""
    path = tmp_path_factory.mktemp("tiny") / "tiny.yaml"
    path.write_text(TINY)
    runs = expand(load_sweep(path))
    table = results_table([fly_run(run, logs=False)["row"] for run in runs])
    assert table.height == 6 and set(table["status"]) == {"ok"}
    return path, _comparable(table)


@pytest.mark.parametrize(
    ("moment", "signum", "group"),
    [
        ("start", signal.SIGINT, True),  # as soon as the sweep's folder is there: before any run flew
        ("no_row", signal.SIGTERM, False),  # 1 s later: the cluster starting or warming up, no row back yet
        ("one_row", signal.SIGTERM, True),
        ("most_rows", signal.SIGINT, False),
    ],
)
def test_an_interrupted_sweep_resumes_to_the_uninterrupted_table(
    tiny, tmp_path, port_8787_taken, moment, signum, group
):
    """The sweep is stopped at one moment by SIGINT or SIGTERM, sent to its process group (as a terminal's Ctrl-C
    reaches the workers too) or to it alone (``kill``): it exits 128 + the signal, keeps every row back, says how
    to resume, and prints no traceback (neither its own nor a worker's).  ``--resume`` then flies the rest, and
    the table equals the reference row for row in every column but VARYING_COLUMNS.  Every wait is bounded."""
    path, reference = tiny
    out = tmp_path / "out"
    command = [sys.executable, "-m", "testbed.cli.main", "sweep", str(path), "--out", str(out), "--workers", "1"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, start_new_session=True
    )
    want = {"start": 0, "no_row": 0, "one_row": 1, "most_rows": 4}[moment]

    def rows() -> int:
        return len(list((out / "runs").glob("*/row.json"))) if (out / "runs").is_dir() else 0

    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / "runs").is_dir() and rows() >= want:
            break
        time.sleep(0.005)
    if moment == "no_row":
        time.sleep(1.0)
    at_signal = rows()
    assert proc.poll() is None, "the sweep ended before it was interrupted"
    if group:
        os.killpg(proc.pid, signum)
    else:
        proc.send_signal(signum)
    try:
        _, err = proc.communicate(timeout=120.0)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 128 + signum, err
    assert "Traceback" not in err and "--resume" in err and signal.Signals(signum).name in err, err
    assert "already in use" not in err and err.count("\n") == 1, err  # the one line, nothing else
    kept = rows()
    assert at_signal <= kept < 6
    if moment == "start":
        assert kept == 0 and not (out / "results.parquet").exists()
    if kept:
        assert pl.read_parquet(out / "results.parquet").height == kept  # the table of what came back
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=180, env=env)
    assert resumed.returncode == 0, resumed.stderr
    assert "Traceback" not in resumed.stderr
    assert f"flew {6 - kept}, {kept} already done" in resumed.stdout
    assert _table(out).equals(reference)


def test_resume_over_damaged_rows_flies_them_again(tiny, tmp_path, capsys):
    """After a whole sweep, one row torn in half and one that is a JSON list: ``--resume`` names each on its own
    stderr line, flies those two runs again, and the table is the reference."""
    path, reference = tiny
    out = tmp_path / "out"
    argv = ["sweep", str(path), "--out", str(out), "--workers", "1"]
    assert main(argv) == 0
    capsys.readouterr()
    torn, listed = sorted((out / "runs").glob("*/row.json"))[:2]
    torn.write_text(torn.read_text()[:100])
    listed.write_text("[]")
    assert main([*argv, "--resume"]) == 0
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if "flown again" in line]
    assert len(lines) == 2 and str(torn) in lines[0] + lines[1] and str(listed) in lines[0] + lines[1]
    assert "Traceback" not in captured.err and "flew 2, 4 already done" in captured.out
    assert _table(out).equals(reference)
