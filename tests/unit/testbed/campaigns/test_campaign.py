"""A sweep's rows, store, table and report without dask (testbed/campaigns/dask_runs.py,
testbed/campaigns/sweep_report.py).

Runs fly on the simplified plant, a few seconds each."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from testbed.campaigns.dask_runs import SweepStore, fly_run, results_table, write_results
from testbed.campaigns.sweep_file import expand, load_sweep
from testbed.campaigns.sweep_report import wilson, write_report

ROOT = Path(__file__).resolve().parents[4]
PAPER = (ROOT / "scenarios" / "paper_diamond.yaml").as_posix()


def _sweep(tmp_path: Path, body: str):
    path = tmp_path / "s.yaml"
    path.write_text(f"name: t\nbase: {PAPER}\nplant: simplified\n{body}")
    return load_sweep(path)


@pytest.mark.parametrize(("k", "n"), [(0, 10), (3, 10), (10, 10), (1, 1), (37, 120)])
def test_wilson_is_the_closed_form(k, n):
    """The Wilson score interval: (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), z the normal 97.5 %
    quantile (1.959963984540054), to 1e-12."""
    z = 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    r = wilson(k, n)
    assert r.low == pytest.approx(max(0.0, centre - half), abs=1e-12)
    assert r.high == pytest.approx(min(1.0, centre + half), abs=1e-12)


def test_rows_say_what_each_run_did(tmp_path):
    """A run that flies, one the envelope stops, and one the schema refuses: each is a row with its reason;
    the row carries the run's place, what varied, and the summary (nested keys joined by '.', lists as JSON)."""
    sweep = _sweep(tmp_path, "seeds: 1\nset: {duration_s: 3.0}\ngrid:\n  envelope.airspeed_max_mps: [50.0, 30.5]\n")
    runs = expand(sweep)
    ok, stopped = (fly_run(r, logs=False)["row"] for r in runs)
    assert ok["status"] == "ok" and ok["reason"] == "" and ok["envelope.airspeed_max_mps"] == 50.0
    assert ok["run"] == 0 and ok["cell"] == 0 and ok["seed"] == 0 and ok["plant"] == "simplified"
    assert isinstance(ok["min_separation_m"], float) and json.loads(ok["min_separation_pair"]) == [2, 3]
    assert "summary.seed" not in ok and "summary.plant" not in ok  # the summary's copies of seed and plant agree
    assert stopped["status"] == "diverged" and "airspeed" in stopped["reason"]
    refused = fly_run(
        expand(_sweep(tmp_path, "random:\n  - {field: log_rate_hz, uniform: [25.0, 50.0]}\n"))[0], logs=False
    )
    assert refused["row"]["status"] == "invalid" and "log_rate_hz" in refused["row"]["reason"]


def test_the_store_keeps_rows_whole_and_resume_keeps_them(tmp_path):
    sweep = _sweep(tmp_path, "seeds: 2\nset: {duration_s: 1.0}\n")
    runs = expand(sweep)
    store = SweepStore(tmp_path / "out", resume=False)
    out = fly_run(runs[0], logs=True)
    store.write(runs[0], out["row"], out["log"])
    assert store.done(runs[0].run_id) and not store.done(runs[1].run_id)
    folder = store.runs_dir / runs[0].run_id
    assert sorted(p.name for p in folder.iterdir()) == ["log.csv", "row.json", "scenario.resolved.yaml"]
    assert (folder / "scenario.resolved.yaml").read_text() == runs[0].scenario_yaml
    assert store.read(runs[0].run_id) == json.loads(json.dumps(out["row"]))
    assert SweepStore(tmp_path / "out", resume=True).done(runs[0].run_id)  # --resume keeps it
    assert not SweepStore(tmp_path / "out", resume=False).done(runs[0].run_id)  # a new sweep starts afresh


def test_the_table_and_the_report(tmp_path):
    """Rows with different columns make one table (a column a row lacks is null), written as Parquet and CSV; the
    report counts each cell's statuses and rates, draws a figure per metric and compares the categorical axis."""
    import polars as pl

    sweep = _sweep(
        tmp_path,
        "seeds: 2\nset: {duration_s: 2.0}\nmetrics: [final_position_error_m, conditions.shape_error_rms_m]\n"
        "grid:\n  controller.position_law: [paper, backstepping]\n",
    )
    rows = [fly_run(r, logs=False)["row"] for r in expand(sweep)]
    rows[3] = {**rows[3], "status": "error", "reason": "RuntimeError: x | y"}
    store = SweepStore(tmp_path / "out", resume=False)
    write_results(store, rows)
    table = pl.read_parquet(store.folder / "results.parquet")
    assert table.height == 4 and table["run"].to_list() == [0, 1, 2, 3]
    assert pl.read_csv(store.folder / "results.csv").columns == table.columns
    assert results_table([{"a": 1}, {"b": "x"}]).to_dicts() == [{"a": 1, "b": None}, {"a": None, "b": "x"}]
    assert "same scenario as an earlier run" not in write_report(sweep, rows, store.folder, 1.0, "w").read_text()
    report = write_report(sweep, rows, store.folder, 1.0, "2 local workers", duplicates=2).read_text()
    assert "2 run(s) resolved to the same scenario as an earlier run (the same run key): each is flown once" in report
    assert "| 1 | paper | 2 | 0 | 2 | 2/2 = 1.00 [0.34, 1.00] |" in report
    assert "| 2 | backstepping | 2 | 1 | 1 | 1/2 = 0.50 [0.09, 0.91] |" in report
    assert "No run has a number for `conditions.shape_error_rms_m`." in report  # no disturbances, no such key
    assert "RuntimeError: x \\| y" in report  # a reason cannot break the table
    assert "### controller.position_law" in report and "Paired by seed" in report
    for name in ("min_separation_m", "final_position_error_m", "compare_controller_position_law"):
        assert (store.folder / "figures" / f"{name}.png").stat().st_size > 1000


def test_the_campaign_bench_derives_its_figures_from_its_rounds(monkeypatch):
    """measure_campaign with the flights and the sweeps replaced by fakes of known times (no dask, no JSBSim):
    the figures are what their definitions give from each round's times, medians over the rounds."""
    import itertools

    from testbed.campaigns import dask_runs as campaign
    from testbed.studies import bench

    rounds = [(1.0, 2.0, 0.45), (1.2, 2.4, 0.5), (0.9, 2.2, 0.5)]  # per round: 2 workers [s], 1 worker [s], a run [s]
    calls = iter(rounds)
    current: tuple = ()

    def run_campaign(runs, store, logs, workers):  # each round sweeps with 2 workers, then with 1
        nonlocal current
        if workers == 2:
            current = next(calls)
        two, one, run_s = current
        rows = [{"status": "ok", "wall_s": run_s}] * len(runs)
        return campaign.CampaignOutcome(rows, len(runs), 0, 9.0, None, two if workers == 2 else one)

    monkeypatch.setattr(campaign, "run_campaign", run_campaign)
    monkeypatch.setattr(campaign, "fly_run", lambda run, logs: {"row": {"status": "ok", "wall_s": 0.0}})
    monkeypatch.setattr(campaign, "warm_up", lambda runs: None)
    clock = itertools.count(0.0, 1.0)  # each perf_counter call 1 s after the last: every serial round takes 1 s
    monkeypatch.setattr(bench.time, "perf_counter", lambda: next(clock))
    camp = bench.measure_campaign(4, 2.0, rounds=3)
    assert camp["flew"] and len(camp["rounds"]) == 3
    assert [r["serial_s"] for r in camp["rounds"]] == [1.0, 1.0, 1.0]
    assert camp["speedups"] == pytest.approx([1.0 / 1.0, 1.0 / 1.2, 1.0 / 0.9])
    assert camp["speedup_2_workers"] == pytest.approx(1.0)
    assert camp["serial_runs_per_s"] == pytest.approx(4.0) and camp["workers_2_runs_per_s"] == pytest.approx(4.0)
    assert camp["workers_1_runs_per_s"] == pytest.approx(4 / 2.2)
    scheduling = sorted((one / 4 - run_s) / (1.0 / 4) for _, one, run_s in rounds)
    assert camp["scheduling_fraction"] == pytest.approx(scheduling[1])
    assert "2 workers" in bench.format_campaign(camp)


def test_pandas_reads_the_results_parquet(tmp_path):
    """pandas, the declared analysis library, reads a sweep's results.parquet (through pyarrow, a dependency for
    this): the table written as the sweep writes it (polars), every value back as written, floats exactly."""
    import pandas as pd

    rows = [
        {"run": 0, "status": "ok", "min_separation_m": 2.2360679774997896, "converged": True, "reason": None},
        {"run": 1, "status": "diverged", "min_separation_m": 0.1 + 0.2, "converged": False, "reason": "stall"},
        {"run": 2, "status": "error", "reason": "RuntimeError: x", "controller.position_law": "backstepping"},
    ]
    store = SweepStore(tmp_path / "out", resume=False)
    write_results(store, rows)
    df = pd.read_parquet(store.folder / "results.parquet")
    assert list(df.columns) == ["run", "status", "min_separation_m", "converged", "reason", "controller.position_law"]
    assert df["run"].tolist() == [0, 1, 2]
    assert df["status"].tolist() == ["ok", "diverged", "error"]
    sep = df["min_separation_m"].tolist()
    assert sep[:2] == [2.2360679774997896, 0.1 + 0.2] and math.isnan(sep[2])  # bit for bit; null reads as NaN
    assert df["converged"].tolist()[:2] == [True, False] and pd.isna(df["converged"].iloc[2])
    assert df["reason"].isna().tolist() == [True, False, False]
    assert df["reason"].tolist()[1:] == ["stall", "RuntimeError: x"]
    assert df["controller.position_law"].isna().tolist() == [True, True, False]
    assert df["controller.position_law"].iloc[2] == "backstepping"


def test_a_grid_over_vectors_and_blocks_makes_a_table(tmp_path):
    """A steady wind vector, a whole wind block and null beside it: the rows fly, the table is written (Parquet
    and CSV) with those columns as JSON text and reads back as written."""
    import polars as pl

    sweep = _sweep(
        tmp_path,
        "set: {duration_s: 1.0}\ngrid:\n  disturbances.wind: [null, {steady_mps: [1.0, 0.0]}]\n"
        "  followers[0].slot_m: [[2.5, -5.0], [3.0, -5.0]]\n",
    )
    rows = [fly_run(r, logs=False)["row"] for r in expand(sweep)]
    assert [r["status"] for r in rows] == ["ok"] * 4
    store = SweepStore(tmp_path / "out", resume=False, name="t")
    write_results(store, rows)
    for table in (pl.read_parquet(store.folder / "results.parquet"), pl.read_csv(store.folder / "results.csv")):
        assert table["disturbances.wind"].to_list() == [None, None, '{"steady_mps":[1.0,0.0]}'] * 1 + [
            '{"steady_mps":[1.0,0.0]}'
        ]
        assert table["followers[0].slot_m"].to_list() == ["[2.5,-5.0]", "[3.0,-5.0]"] * 2


def test_rows_hold_no_nan(tmp_path):
    """A summary's NaN (a link statistic with nothing to count) is None in the row, in memory as on disk: JSON
    has no NaN, and the table of rows read back equals the table of the rows flown."""
    from testbed.campaigns.dask_runs import _row

    run = expand(_sweep(tmp_path, "set: {duration_s: 1.0}\n"))[0]
    row = _row(run, "ok", "", {"a": math.nan, "b": {"c": math.inf}, "d": [1.0, math.nan]}, 0.5, "w")
    assert row["a"] is None and row["b.c"] is None and row["d"] == "[1.0,null]"
    store = SweepStore(tmp_path / "out", resume=False, name="t")
    store.write(run, row, None)
    assert store.read(run.run_id) == row


def test_resume_flies_damaged_rows_again_and_says_so(tmp_path):
    """A torn row (half its JSON), a row that is a list, a row that is a folder, another run's row and one with no
    status: each is reported and removed, so the run counts as not done; a whole row stays done."""
    sweep = _sweep(tmp_path, "seeds: 6\nset: {duration_s: 1.0}\n")
    runs = expand(sweep)
    store = SweepStore(tmp_path / "out", resume=False, name="t")
    out = fly_run(runs[0], logs=False)
    store.write(runs[0], out["row"], None)
    text = store.row_path(runs[0].run_id).read_text()
    bad = {
        1: text[: len(text) // 2],
        2: "[1, 2]",
        4: text.replace(runs[0].run_id, "0123456789abcdef"),
        5: text.replace('"status": "ok"', '"status": "fine"').replace(runs[0].run_id, runs[5].run_id),
    }
    for k, body in bad.items():
        store.row_path(runs[k].run_id).parent.mkdir()
        store.row_path(runs[k].run_id).write_text(body)
    store.row_path(runs[3].run_id).mkdir(parents=True)
    resumed = SweepStore(tmp_path / "out", resume=True, name="t")
    damaged = resumed.check_rows(runs)
    assert [d.path for d in damaged] == [store.row_path(runs[k].run_id) for k in (1, 2, 3, 4, 5)]
    reasons = [d.reason for d in damaged]
    assert reasons[0].startswith("is not whole JSON") and reasons[1] == "holds list, not a row (a mapping)"
    assert reasons[2] == "is not a file" and "not of" in reasons[3] and "status 'fine'" in reasons[4]
    assert all("\n" not in d.line() and d.line().endswith("the run is flown again") for d in damaged)
    assert [resumed.done(r.run_id) for r in runs] == [True] + [False] * 5
    assert resumed.check_rows(runs) == []  # removed: the next check finds nothing


def test_a_resume_into_another_sweeps_folder_is_refused(tmp_path, capsys):
    """The folder keeps its sweep's name (sweep.json); --resume with another sweep is one line naming the folder,
    exit 2, and the folder is as it was.  Without --resume the folder is the new sweep's."""
    from controller.errors import ConfigError
    from tests.unit.testbed.refusals import refused

    out = tmp_path / "out"
    SweepStore(out, resume=False, name="first")
    (out / "runs" / "abc").mkdir()
    text = refused(ConfigError, SweepStore, out, True, "second")
    assert f"--out = {str(out)!r}: holds the sweep 'first', not 'second'" in text
    assert json.loads((out / "sweep.json").read_text()) == {"name": "first"} and (out / "runs" / "abc").is_dir()
    assert SweepStore(out, resume=True, name="first").done("abc") is False  # the same sweep resumes
    (out / "sweep.json").unlink()
    assert "holds runs but no sweep.json" in refused(ConfigError, SweepStore, out, True, "first")
    SweepStore(out, resume=False, name="second")
    assert json.loads((out / "sweep.json").read_text()) == {"name": "second"}


def test_a_results_path_that_is_a_folder_is_refused_before_anything_flies(tmp_path, capsys):
    """results.parquet (or .csv) that is a folder is not the sweep's to replace or remove: one line, exit 3."""
    from testbed.cli.main import EXIT_ENVIRONMENT, main

    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"name: t\nbase: {PAPER}\nplant: simplified\nset: {{duration_s: 1.0}}\n")
    out = tmp_path / "out"
    (out / "results.csv").mkdir(parents=True)
    (out / "results.csv" / "mine").write_text("x")
    for resume in ([], ["--resume"]):
        code = main(["sweep", str(sweep), "--out", str(out), *resume])
        err = capsys.readouterr().err
        assert code == EXIT_ENVIRONMENT, err
        assert err.count("\n") == 1 and "results.csv" in err and "is a folder" in err and "Traceback" not in err
        assert (out / "results.csv" / "mine").read_text() == "x" and not (out / "runs").exists()


FULL_DISK = """
import sys
from testbed.campaigns.dask_runs import SweepStore, write_results
from testbed.files.writing import OutputError
store = SweepStore(sys.argv[1], resume=False, name="t")
rows = [{"run": k, "status": "ok", "x": k * 0.1, "text": "y" * 40} for k in range(20000)]
try:
    write_results(store, rows)
except OutputError as exc:
    print("OutputError", exc)
"""


def test_a_full_disk_leaves_no_temporary_table(tmp_path):
    """A 100 kB file size limit (RLIMIT_FSIZE: a write past it fails as on a full disk) under a table of about
    1 MB: one OutputError line naming the results file, and nothing but the sweep's own files in the folder."""
    import resource
    import signal
    import subprocess
    import sys

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))

    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-c", FULL_DISK, str(out)], capture_output=True, text=True, timeout=120, preexec_fn=limit
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("OutputError") and "results." in done.stdout and "File too large" in done.stdout
    assert done.stdout.count("\n") == 1
    assert sorted(p.name for p in out.iterdir()) == ["runs", "sweep.json"]


def test_every_column_a_run_gives_is_a_known_column(tmp_path):
    """The metric names load checks against (known_columns) are every column a run's row can have: a run with
    each part of the conditions (wind and turbulence, jsbsim turbulence's note on the simplified plant, sensors,
    links with loss, a fault) and one with no conditions give only known columns.  A key the summary gains
    without known_columns knowing it fails here (a sweep naming it would be refused)."""
    from testbed.campaigns.sweep_file import known_columns

    sweep = _sweep(
        tmp_path,
        'set: {duration_s: 1.0}\nrandom:\n  - {field: "followers[*].position_m", uniform: [-0.1, 0.1], add: true}\n'
        "grid:\n  disturbances: [{}, {wind: {steady_mps: [1.0, 0.0], turbulence: {level: light}},"
        " jsbsim_turbulence: {level: light}, sensor_preset: rtk,"
        " links: {all_edges: {delay_s: 0.02, loss: {probability: 0.2}}},"
        " faults: [{follower: 2, kind: elevator_stuck, at_s: 0.5}]}]\n",
    )
    known = set(known_columns(sweep))
    rows = [fly_run(r, logs=False)["row"] for r in expand(sweep)]
    assert [r["status"] for r in rows] == ["ok", "ok"], [r["reason"] for r in rows]
    assert "conditions.packets.loss_rate" in rows[1] and "conditions.turbulence.sigma_u_mps" in rows[1]
    for row in rows:
        assert set(row) - known == set()
