"""The runner's files: reproducible logs, an interrupted run's log, analyze and compare."""

import json
import subprocess
import sys

import pandas as pd
import pytest

from testbed import run_scenario
from testbed.analyze import analyze_log
from testbed.compare import compare_scenario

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
            "testbed.cli",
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
    df = pd.read_csv(log)
    assert len(df) > 0 and len(df) % 4 == 0
    assert df.t.max() > 0.5 and set(df.uav) == {1, 2, 3, 4}


def test_divergence_stops_cleanly_and_keeps_the_log(tmp_path):
    """A flight that leaves its envelope stops cleanly, says when and why, and keeps its log.
    Here the envelope caps the airspeed at 31 m/s, which the followers pass within 0.5 s of
    accelerating towards their slots (they reach 33 m/s)."""
    import dataclasses

    from testbed.scenario import load_scenario

    sc = load_scenario("scenarios/paper_diamond.yaml")
    sc = dataclasses.replace(sc, envelope=dataclasses.replace(sc.envelope, airspeed_max_mps=31.0))
    r = run_scenario(sc, plant="simplified", duration_s=10.0, out_dir=tmp_path)
    assert not r.success and "airspeed above 31" in r.message
    assert 0.0 < r.summary["divergence"]["time_s"] < 2.0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["diverged"] and s["divergence"]["time_s"] == pytest.approx(r.summary["divergence"]["time_s"])
    assert len(pd.read_csv(tmp_path / "log.csv")) > 0


def test_the_chunked_log_reader_gives_pandas_frame(tmp_path, monkeypatch):
    """testbed.logs.read_csv_log (chunks joined) is pd.read_csv's frame exactly: values, dtypes, index."""
    from testbed import logs

    run_scenario("scenarios/paper_diamond.yaml", plant="simplified", duration_s=1.0, out_dir=tmp_path)
    monkeypatch.setattr(logs, "READ_CHUNK_ROWS", 37)  # 204 rows: six chunks, the last one short
    whole = pd.read_csv(tmp_path / "log.csv")
    chunked = logs.read_csv_log(tmp_path / "log.csv")
    assert len(whole) == 204
    pd.testing.assert_frame_equal(chunked, whole, check_exact=True)
