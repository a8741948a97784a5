"""testbed.api's own functions, :func:`compare` and :func:`read_sweep`, on the simplified plant (no JSBSim).

compare is checked against the calls it stands for (``fly`` of the same scenario, duration and plant: the same
log, bit for bit, through the CSV file instead of memory); read_sweep against the rows that went into the table
(the JSON rows of the runs, read back from the file through pandas and pyarrow instead of polars).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pandas as pd
import pytest

from testbed import api
from testbed.campaigns.dask_runs import SweepStore, fly_run, write_results
from testbed.campaigns.sweep_file import expand, load_sweep
from testbed.flight import run as flight_run

ROOT = Path(__file__).resolve().parents[3]
PAPER = ROOT / "scenarios" / "paper_diamond.yaml"
SHORT_S = 2.0  # [s] long enough for 101 logged ticks per follower at 50 Hz, a tenth of a second of CPU


def _same_flight(a: api.FlightResult, b: api.FlightResult) -> None:
    """Two flights of one plan on one plant: the same log (every value exact) and summary (but its wall time)."""
    pd.testing.assert_frame_equal(a.log, b.log, check_exact=True)
    strip = {"wall_time_s"}  # where and how fast it ran
    assert {k: v for k, v in a.summary.items() if k not in strip} == {
        k: v for k, v in b.summary.items() if k not in strip
    }
    assert (a.status, a.plant, a.message) == (b.status, b.plant, b.message)
    assert a.plan.scenario == b.plan.scenario and a.plan.findings == b.plan.findings


def test_compare_flies_what_fly_flies(tmp_path):
    """compare's flight on a plant is ``fly`` of the same file, plant and duration: the log bit for bit (compare
    keeps it in memory, fly reads back its log.csv) and the summary; the duration is the one asked for."""
    results = api.compare(PAPER, plants=("simplified",), duration_s=SHORT_S)
    assert list(results) == ["simplified"]
    alone = api.fly(PAPER, "simplified", duration_s=SHORT_S, out_dir=tmp_path / "alone")
    _same_flight(results["simplified"], alone)
    log = results["simplified"].log
    assert results["simplified"].status is api.Status.COMPLETED and results["simplified"].out_dir is None
    assert log.t.max() == pytest.approx(SHORT_S, abs=1e-9)  # t is a multiple of the 0.02 s log step, summed
    assert len(log) == 4 * (round(SHORT_S * 50) + 1)  # 4 followers, 50 Hz log, t = 0 and t = SHORT_S included


def test_compare_takes_a_loaded_scenario_and_its_duration(tmp_path):
    """A Scenario (not a path), and no duration_s: the scenario's own duration flies (a 1.5 s file on top of
    paper_diamond through ``base:``)."""
    path = tmp_path / "short.yaml"
    path.write_text(f"base: {PAPER.as_posix()}\nname: short\nduration_s: 1.5\n")
    scenario = api.load_scenario(path)
    results = api.compare(scenario, plants=("simplified",))
    _same_flight(results["simplified"], api.fly(scenario, "simplified"))
    assert results["simplified"].plan.scenario.duration_s == 1.5
    assert results["simplified"].log.t.max() == pytest.approx(1.5, abs=1e-9)


def test_compare_plans_once_and_flies_each_plant_in_order(monkeypatch):
    """Both plants fly the one plan object (planned once), in the order asked.  The flights are stood in for by
    the simplified plant (this test flies no JSBSim): what is checked is what compare hands to fly_plan."""
    planned: list = []
    flown: list[tuple[object, str]] = []
    real_plan, real_fly = api.plan_flight, flight_run.fly_plan

    def plan_flight(*args, **kwargs):
        planned.append(real_plan(*args, **kwargs))
        return planned[-1]

    def fly_plan(plan, plant, **kwargs):
        flown.append((plan, plant))
        return dataclasses.replace(real_fly(plan, "simplified", **kwargs), plant=plant)

    monkeypatch.setattr(api, "plan_flight", plan_flight)
    monkeypatch.setattr(api, "fly_plan", fly_plan)
    results = api.compare(PAPER, plants=("jsbsim", "simplified"), duration_s=0.5)
    assert len(planned) == 1
    assert [p for _, p in flown] == ["jsbsim", "simplified"] and list(results) == ["jsbsim", "simplified"]
    assert flown[0][0] is flown[1][0]  # one plan, the replanned one
    assert flown[0][0].scenario.duration_s == 0.5 and flown[0][0].formation is planned[0].formation


def test_an_interrupted_flight_ends_the_comparison(monkeypatch):
    """A flight that comes back interrupted (the notebook's Ctrl-C) is the last: the next plant is not flown."""
    real_fly = flight_run.fly_plan
    flown: list[str] = []

    def fly_plan(plan, plant, **kwargs):
        flown.append(plant)
        return dataclasses.replace(real_fly(plan, "simplified", **kwargs), status=api.Status.INTERRUPTED)

    monkeypatch.setattr(api, "fly_plan", fly_plan)
    results = api.compare(PAPER, plants=("simplified", "jsbsim"), duration_s=0.2)
    assert flown == ["simplified"] and list(results) == ["simplified"]


@pytest.mark.parametrize(
    ("plants", "duration_s", "field"),
    [
        (("simplified", "xplane"), None, "plants"),
        (("simplified", "simplified"), None, "plants"),
        ((), None, "plants"),
        (("simplified",), -1.0, "duration_s"),
    ],
)
def test_compare_refuses_before_flying(monkeypatch, plants, duration_s, field):
    def fly_plan(*args, **kwargs):
        raise AssertionError("compare flew before refusing")

    monkeypatch.setattr(api, "fly_plan", fly_plan)
    with pytest.raises(api.ConfigError, match=field):
        api.compare(PAPER, plants=plants, duration_s=duration_s)


def _missing(value) -> bool:
    return value is None or value is pd.NA or (isinstance(value, float) and math.isnan(value))


def test_read_sweep_gives_the_rows_that_went_in(tmp_path):
    """Two flown runs and one refused (no summary: its summary columns are missing) written as ``formation
    sweep`` writes them; read_sweep gives back every row's every value (floats exact: Parquet stores the
    doubles), the columns in first-seen order, from the folder or from the file."""
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(
        f"name: t\nbase: {PAPER.as_posix()}\nplant: simplified\nseeds: 2\nset: {{duration_s: 1.0}}\n"
        'random:\n  - {field: "followers[*].position_m", uniform: [-1.0, 1.0], add: true}\n'
    )
    runs = expand(load_sweep(sweep_file))
    refused = dataclasses.replace(runs[1], index=2, plan=None, error="a refused run's reason", run_id="refused")
    rows = [fly_run(run, logs=False)["row"] for run in (*runs, refused)]
    write_results(SweepStore(tmp_path / "out", resume=False), rows)

    table = api.read_sweep(tmp_path / "out")
    columns = list(dict.fromkeys(key for row in rows for key in row))
    assert isinstance(table, pd.DataFrame) and list(table.columns) == columns and len(table) == 3
    assert table.status.tolist() == ["ok", "ok", "invalid"] and table.run.tolist() == [0, 1, 2]
    for k, row in enumerate(rows):
        for column in columns:
            got = table[column].iloc[k]
            if column not in row or row[column] is None:
                assert _missing(got), (k, column, got)
            else:
                assert got == row[column], (k, column, got, row[column])
    pd.testing.assert_frame_equal(api.read_sweep(tmp_path / "out" / "results.parquet"), table)


def test_read_sweep_names_the_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"results\.parquet"):
        api.read_sweep(tmp_path)
