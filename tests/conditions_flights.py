"""What the tests of the real conditions share: scenario files on top of the paper's diamond, flights
that must fly to their end, one follower's rows, and the turbulent scenario both plants' tests fly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from testbed.flight.result import FlightResult as RunResult
from testbed.flight.run import run_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper_diamond.yaml"
DT = 0.01  # paper_diamond's control period [s] (100 Hz)

TURBULENT = """
duration_s: 3.0
log_rate_hz: 100.0
disturbances:
  wind:
    steady_mps: [-4.0, 0.5]
    turbulence: {level: moderate}
"""
"""Moderate turbulence in a steady wind with an updraft, 3 s logged every tick."""

MIXED = """
disturbances:
  wind:
    turbulence: {level: light}
  sensor_preset: rtk
  links:
    all_edges: {delay_s: 0.05, loss: {probability: 0.2}}
"""
"""Turbulence, RTK sensors and lossy, late links: every random stream of a flight at once."""


def scenario_file(folder: Path, name: str, body: str, base: Path = PAPER) -> Path:
    """A scenario ``name``.yaml in ``folder``: ``base`` with ``body`` on top."""
    path = folder / f"{name}.yaml"
    path.write_text(f"base: {base}\n{body}")
    return path


def fly_to_the_end(scenario, plant: str, **kwargs) -> RunResult:
    """The result of a flight that must fly to its end."""
    result = run_scenario(scenario, plant=plant, **kwargs)
    assert result.success, result.message
    return result


def follower(log: pd.DataFrame, i: int) -> pd.DataFrame:
    """Follower i's rows (1-based), in time order, indexed from 0."""
    return log[log["uav"] == i].sort_values("t").reset_index(drop=True)


def assert_the_seed_rule(folder: Path, plant: str) -> None:
    """:data:`MIXED`, 3 s on ``plant``: two flights with seed 0 write identical log.csv bytes (exact: every
    stream is a function of the seed alone and the plants are deterministic); seed 1 gives another log, with
    another wind at every follower at tick 0 (another field at the same starts), other measurement errors
    (meas - truth) on the noisy channels, other link columns and other packet counts."""
    path = scenario_file(folder, "mixed", MIXED)
    a = fly_to_the_end(path, plant, duration_s=3.0, out_dir=folder / "a")
    fly_to_the_end(path, plant, duration_s=3.0, out_dir=folder / "b")
    c = fly_to_the_end(path, plant, duration_s=3.0, seed=1, out_dir=folder / "c")
    bytes_a = (folder / "a" / "log.csv").read_bytes()
    assert bytes_a == (folder / "b" / "log.csv").read_bytes()
    assert bytes_a != (folder / "c" / "log.csv").read_bytes()
    la, lc = a.log, c.log
    start_a, start_c = la[la["t"] == 0.0], lc[lc["t"] == 0.0]
    assert np.all(start_a["wind_x"].to_numpy() != start_c["wind_x"].to_numpy())
    assert np.all(start_a["wind_z"].to_numpy() != start_c["wind_z"].to_numpy())
    for ch in ("x", "z", "V", "gamma", "q"):
        err_a = (la[f"meas_{ch}"] - la[ch]).to_numpy()
        err_c = (lc[f"meas_{ch}"] - lc[ch]).to_numpy()
        assert np.mean(err_a[: len(err_c)] != err_c[: len(err_a)]) > 0.99, ch
    assert not la["link_delivered"].equals(lc["link_delivered"])
    assert a.summary["conditions"]["packets"] != c.summary["conditions"]["packets"]
