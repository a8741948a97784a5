"""`formation trim` and `formation response` as a user runs them."""

import json
import subprocess
import sys

import pandas as pd
import pytest


def formation(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "testbed.cli.main", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


# Every test that gets past argument parsing is a `formation` process (mostly imports): the
# fast lane keeps only the ones argparse refuses.
@pytest.mark.slow
@pytest.mark.parametrize("plant", ["jsbsim", "simplified"])
def test_trim_prints_one_json_object(plant):
    r = formation("trim", "--airspeed", "30", "--altitude", "300", "--plant", plant)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in (
        "plant",
        "airspeed_mps",
        "altitude_m",
        "gamma_rad",
        "density_kg_m3",
        "alpha_rad",
        "elevator_rad",
        "thrust_n",
    ):
        assert key in d
    assert d["plant"] == plant and -0.1 < d["elevator_rad"] < 0.0 and 12.0 < d["thrust_n"] < 15.0


@pytest.mark.slow
def test_no_trim_exits_1_naming_the_limit():
    r = formation("trim", "--airspeed", "12", "--altitude", "300")
    assert r.returncode == 1
    assert "stall limit hit" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "args, field",
    [
        pytest.param(("--airspeed", "-3"), "airspeed", marks=pytest.mark.slow),  # refused after the imports
        (("--airspeed", "fast"), "airspeed"),
        (("--altitude", "nan"), "altitude"),
        (("--plant", "xplane"), "plant"),
    ],
)
def test_bad_input_exits_2_in_one_line(args, field):
    r = formation("trim", *args)
    assert r.returncode == 2
    assert field in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_response_writes_csv_plot_and_summary(tmp_path):
    out = tmp_path / "resp"
    r = formation(
        "response",
        "--input",
        "thrust-step",
        "--amplitude",
        "5",
        "--duration",
        "3",
        "--plant",
        "both",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    log = pd.read_csv(out / "response.csv")
    for col in ("t", "plant", "x", "z", "V", "gamma", "alpha", "q", "thrust_n", "elevator_rad"):
        assert col in log.columns
    assert set(log.plant) == {"jsbsim", "simplified"}
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["difference"]) >= {"V", "gamma", "alpha", "q"}
    assert (out / "response.png").stat().st_size > 10_000
    # the thrust step acts through JSBSim's default thrust lag, the simplified plant's at once
    j = log[log.plant == "jsbsim"].reset_index(drop=True)
    s = log[log.plant == "simplified"].reset_index(drop=True)
    k = int((j.t - 1.05).abs().idxmin())
    assert s.thrust_n[k] - s.thrust_n[0] == pytest.approx(5.0, abs=1e-9)
    assert j.thrust_n[k] - j.thrust_n[0] < 4.0
