"""The runner's files: reproducible logs, an interrupted run's log, analyze and compare."""

import json
import subprocess
import sys

import pandas as pd
import pytest

from testbed.analysis.analyze_log import analyze_log
from testbed.files import log_csv as logs
from testbed.flight.run import run_scenario
from testbed.studies.compare_plants import compare_scenario

SHORT = 4.0  # seconds: enough for the formation to be under way, cheap enough to fly several times


def test_same_scenario_and_seed_give_byte_identical_logs(tmp_path):
    for k in (1, 2):
        run_scenario("scenarios/paper_diamond.yaml", plant="jsbsim", duration_s=SHORT, out_dir=tmp_path / str(k))
    assert (tmp_path / "1" / "log.csv").read_bytes() == (tmp_path / "2" / "log.csv").read_bytes()


def test_analyze_reproduces_the_runs_summary(tmp_path):
    r = run_scenario("scenarios/paper_diamond.yaml", plant="simplified", duration_s=SHORT, out_dir=tmp_path)
    again = analyze_log(tmp_path / "log.csv", tmp_path / "analysis", plots=False)
    assert {k: v for k, v in again.items() if k != "wall_time_s"} == {
        k: v for k, v in r.summary.items() if k != "wall_time_s"
    }


@pytest.mark.slow
def test_compare_of_a_plant_with_itself_is_zero(tmp_path):
    s = compare_scenario(
        "scenarios/paper_diamond.yaml", tmp_path, duration_s=SHORT, plants=("simplified", "simplified")
    )
    assert all(d["rms"] == 0.0 and d["max_abs"] == 0.0 for d in s["difference"].values())
    assert (tmp_path / "compare.csv").is_file() and (tmp_path / "plots" / "states.png").is_file()


def test_resolved_scenario_reproduces_the_run(tmp_path):
    run_scenario("scenarios/v_six.yaml", plant="simplified", duration_s=2.0, out_dir=tmp_path / "a")
    run_scenario(tmp_path / "a" / "scenario.resolved.yaml", plant="simplified", out_dir=tmp_path / "b")
    assert (tmp_path / "a" / "log.csv").read_bytes() == (tmp_path / "b" / "log.csv").read_bytes()


@pytest.mark.slow
def test_an_interrupted_run_leaves_a_readable_log(tmp_path):
    """Kill a `formation run` part-way (SIGKILL: nothing can clean up); the CSV up to the last
    flush (every 1 s of flight) must parse and hold whole ticks."""
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "testbed.cli.main",
            "run",
            "scenarios/paper_diamond.yaml",
            "--plant",
            "jsbsim",
            "--out",
            str(out),
            "--no-plots",
            "--quiet",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    log = out / "log.csv"
    try:
        import time

        deadline = time.time() + 120
        while time.time() < deadline:
            if log.is_file() and log.stat().st_size > 200_000:
                break
            time.sleep(0.2)
    finally:
        proc.kill()
        proc.wait()
    df = logs.read_csv_log(log)  # a SIGKILL inside a write can tear the last tick; the reader drops it
    assert len(df) > 0 and len(df) % 4 == 0
    assert df.t.max() > 0.5 and set(df.uav) == {1, 2, 3, 4}


def test_divergence_stops_cleanly_and_keeps_the_log(tmp_path):
    """A flight that leaves its envelope stops cleanly, says when and why, and keeps its log.
    Here the envelope caps the airspeed at 31 m/s, which the followers pass within 0.5 s of
    accelerating towards their slots (they reach 33 m/s)."""
    import dataclasses

    from testbed.scenario.loading import load_scenario

    sc = load_scenario("scenarios/paper_diamond.yaml")
    sc = dataclasses.replace(sc, envelope=dataclasses.replace(sc.envelope, airspeed_max_mps=31.0))
    r = run_scenario(sc, plant="simplified", duration_s=10.0, out_dir=tmp_path)
    assert not r.success and "airspeed above 31" in r.message
    assert 0.0 < r.summary["divergence"]["time_s"] < 2.0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["diverged"] and s["divergence"]["time_s"] == pytest.approx(r.summary["divergence"]["time_s"])
    assert len(pd.read_csv(tmp_path / "log.csv")) > 0


def test_the_chunked_log_reader_gives_pandas_frame(tmp_path, monkeypatch):
    """testbed.files.log_csv.read_csv_log (chunks joined) is pd.read_csv's frame exactly: values, dtypes, index."""
    run_scenario("scenarios/paper_diamond.yaml", plant="simplified", duration_s=1.0, out_dir=tmp_path)
    monkeypatch.setattr(logs, "READ_CHUNK_ROWS", 37)  # 204 rows: six chunks, the last one short
    whole = pd.read_csv(tmp_path / "log.csv")
    chunked = logs.read_csv_log(tmp_path / "log.csv")
    assert len(whole) == 204
    pd.testing.assert_frame_equal(chunked, whole, check_exact=True)


def test_a_full_disk_gives_back_the_room_of_the_summary(tmp_path, monkeypatch):
    """The disk fills during the flight (ENOSPC after 150 kB of log), and the summary's first write finds it
    full too: the runner cuts whole rows off the log's end, summarises what is left, and still raises the
    log's error (exit 3 on the command line)."""
    import errno

    from testbed.files import log_csv as logs_module
    from testbed.files.writing import OutputError
    from testbed.flight import run as runner_module

    real_write_all = logs_module.CsvLogWriter._write_all
    disk_size = 150_000  # the log's file may grow to this; a truncation gives the space back, as on a disk

    def disk(self, view):
        left = max(0, disk_size - self._file.tell())
        if view.nbytes > left:
            real_write_all(self, view[:left])
            raise OSError(errno.ENOSPC, "No space left on device")
        real_write_all(self, view)

    real_json = runner_module.write_json_atomic
    calls = []

    def summary_once_full(path, data):
        calls.append(path)
        if len(calls) == 1:
            raise OutputError(f"{path}: cannot write: No space left on device")
        real_json(path, data)

    monkeypatch.setattr(logs_module.CsvLogWriter, "_write_all", disk)
    monkeypatch.setattr(runner_module, "write_json_atomic", summary_once_full)
    out = tmp_path / "run"
    with pytest.raises(OutputError, match="No space left on device"):
        run_scenario("scenarios/paper_diamond.yaml", plant="simplified", out_dir=out)
    summary = json.loads((out / "summary.json").read_text())
    text = (out / "log.csv").read_text()
    assert text.endswith("\n") and len(text) < 150_000
    rows = text.count("\n") - 1
    assert summary["log_rows_cut_for_summary"] > 0 and "No space left" in summary["log_error"]
    assert summary["n_followers"] == 4 and 0.0 < summary["duration_s"] < 60.0
    # the summary is of the log as it is read: its whole ticks (4 rows each, 50 Hz, the first at t = 0)
    assert rows - rows % 4 == 4 * (round(summary["duration_s"] * 50) + 1)


def test_plots_that_cannot_be_written_keep_the_log_and_the_summary(tmp_path, monkeypatch):
    import errno

    import testbed.analysis.plots
    from testbed.files.writing import OutputError

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(testbed.analysis.plots, "make_plots", full)
    out = tmp_path / "run"
    with pytest.raises(OutputError, match="cannot write the plots: No space left on device"):
        run_scenario("scenarios/paper_diamond.yaml", plant="simplified", duration_s=SHORT, out_dir=out, plots=True)
    summary = json.loads((out / "summary.json").read_text())
    assert "No space left" in summary["plots_error"] and "log_error" not in summary
    assert summary["files"] == ["log.csv", "scenario.resolved.yaml", "summary.json"]
