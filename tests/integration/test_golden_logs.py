"""Golden logs: the law and the loop against committed records of their flight (JSBSim's check cases).

``data/golden/paper_diamond_simplified_10s.csv.gz`` and ``paper_diamond_jsbsim_5s.csv.gz`` are the
``log.csv`` of ``formation run scenarios/paper_diamond.yaml --plant P --duration D --no-plots``,
gzipped (``gzip -9 -n``), written when the law became one source and again when the log
gained its ``sync_progress`` column (every other column bit for bit the same), and once more
when the path starts moved back for the leader's initial acceleration (under 0.03 mm, which moved
the logs by at most 1.5e-6 of a column's range, largest in f_ie and b_z); regenerate them
the same way, and only for a change meant to alter the flight or the log's columns.

Tolerance: every column within 1e-9 of its own largest magnitude in the golden log.  Why that
number, measured (``formation run`` flights, the same machine):

* rounding: moving one start coordinate by one ulp changes the logs by at most 4.7e-13
  (simplified, 10 s; :func:`test_a_one_ulp_change_stays_far_inside_the_tolerance`) and 6.7e-13
  (JSBSim, 5 s, measured the same way) of a column's range.  That is how far the closed
  loop amplifies last-bit differences, such as another libm's exp or tanh would make; the bound
  leaves a factor of 1500 for them.  (The JIT-disabled source writes the same bytes as the
  compiled one here.)
* a real change: one gain moved by 1e-6 of its value (k21 or k24) changes the logs by 1.8e-6 to
  2.0e-6 of a column's range, 1800 times the bound; :func:`test_a_gain_change_of_one_part_per_million_fails`
  checks that such a change is caught.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from testbed.flight.run import run_scenario
from testbed.scenario.loading import load_scenario

GOLDEN = Path(__file__).parent / "data" / "golden"
SCENARIO = Path(__file__).parents[2] / "scenarios" / "paper_diamond.yaml"
TOLERANCE = 1e-9  # of each column's largest magnitude (module docstring)


def worst_difference(log: pd.DataFrame, golden: pd.DataFrame) -> tuple[float, str]:
    """The largest |log - golden| over the columns, relative to the column's largest |golden|."""
    assert list(log.columns) == list(golden.columns) and log.shape == golden.shape
    worst, where = 0.0, ""
    for col in golden.columns:
        u, v = log[col].to_numpy(float), golden[col].to_numpy(float)
        scale = max(float(np.max(np.abs(v))), 1e-300)
        d = float(np.max(np.abs(u - v))) / scale
        if d > worst:
            worst, where = d, col
    return worst, where


def fly(plant: str, duration_s: float, scenario=None) -> pd.DataFrame:
    result = run_scenario(scenario or load_scenario(SCENARIO), plant=plant, duration_s=duration_s)
    assert result.success, result.message
    return result.log


@pytest.mark.parametrize(
    "plant, duration_s",
    [("simplified", 10.0), pytest.param("jsbsim", 5.0, marks=pytest.mark.slow)],
)
def test_the_flight_is_the_golden_flight(plant, duration_s):
    golden = pd.read_csv(GOLDEN / f"paper_diamond_{plant}_{duration_s:g}s.csv.gz")
    worst, column = worst_difference(fly(plant, duration_s), golden)
    assert worst <= TOLERANCE, f"column {column} differs by {worst:.3g} of its range"


def test_a_gain_change_of_one_part_per_million_fails():
    scenario = load_scenario(SCENARIO)
    c = scenario.controller
    changed = dataclasses.replace(
        scenario,
        controller=dataclasses.replace(c, velocity=dataclasses.replace(c.velocity, k21=c.velocity.k21 * (1 + 1e-6))),
    )
    golden = pd.read_csv(GOLDEN / "paper_diamond_simplified_10s.csv.gz")
    worst, _ = worst_difference(fly("simplified", 10.0, changed), golden)
    assert worst > 100 * TOLERANCE


def test_a_one_ulp_change_stays_far_inside_the_tolerance():
    # The other side of the bound: a last-bit change (what another libm would make) stays at least
    # 100 times inside it (measured 4.7e-13 of a column's range, module docstring).
    scenario = load_scenario(SCENARIO)
    f0 = scenario.followers[0]
    x0 = float(np.nextafter(f0.position_m[0], 0.0))
    moved = dataclasses.replace(
        scenario, followers=(dataclasses.replace(f0, position_m=(x0, f0.position_m[1])), *scenario.followers[1:])
    )
    golden = pd.read_csv(GOLDEN / "paper_diamond_simplified_10s.csv.gz")
    worst, _ = worst_difference(fly("simplified", 10.0, moved), golden)
    assert 0.0 < worst < TOLERANCE / 100
