"""The out-of-tree example law (examples/consensus_law.py) flies on both plants from a scenario that names it,
through the same loop, log and summary as the paper's law."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

from controller.law_registry import COMPILED_LAW_FIELDS
from testbed.files.log_csv import BASE_COLUMNS, COLUMNS
from testbed.flight.result import Status
from testbed.flight.run import fly
from testbed.scenario.loading import load_scenario

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def consensus_scenario(tmp_path_factory) -> Path:
    importlib.import_module("examples.consensus_law")  # registers "consensus" (the documented API)
    path = tmp_path_factory.mktemp("law") / "consensus.yaml"
    path.write_text(
        f"base: {ROOT / 'scenarios' / 'paper_diamond.yaml'}\n"
        "name: consensus_diamond\n"
        "duration_s: 30.0\n"
        "controller: {position_law: consensus, law_params: {k_leader: 0.3, k_consensus: 0.2}}\n",
        encoding="utf-8",
    )
    return path


@pytest.mark.slow
@pytest.mark.parametrize("plant", ["simplified", "jsbsim"])
def test_the_consensus_example_flies_with_the_paper_laws_log_and_summary(consensus_scenario, plant):
    result = fly(consensus_scenario, plant)
    paper = fly(load_scenario(ROOT / "scenarios" / "paper_diamond.yaml"), plant, duration_s=2.0)
    assert result.status is Status.COMPLETED, result.message
    # the columns every law has, then the law's own; the compiled laws' terms (the paper's l, eps, S_ie) are not
    # this law's, so its log does not carry them
    assert list(result.log.columns) == [*BASE_COLUMNS, "leader_error_m", "disagreement_m"]
    assert set(paper.log.columns) - set(result.log.columns) == set(COMPILED_LAW_FIELDS) & set(COLUMNS)
    assert list(result.summary) == list(paper.summary)
    assert result.summary.ppc_violation is None and paper.summary.ppc_violation is False
    s = result.summary
    # the Table 1 diamond converges under the consensus law too: every follower within the 0.5 m threshold
    # (scenario's convergence_threshold_m) by the end, and no pair ever within the 1 m collision radius
    assert s.converged and s.final_position_error_m is not None and s.final_position_error_m < 0.5
    assert not s.collided and s.min_separation_m is not None and s.min_separation_m > 1.0
    # its own columns hold what it computed.  Converged, every |e| <= 0.5 m (the scenario's threshold); the own
    # estimate differs from the leader by the observer's error (millimetres), and on the diamond's graph every
    # follower hears one other, so |disagreement| <= |e_i| + |e_j| <= 1 m
    last = result.log[result.log["t"] == result.log["t"].max()]
    assert (last["leader_error_m"] < 0.5).all() and (last["disagreement_m"] < 1.0).all()
    assert result.log["V_cmd"].notna().all()


@pytest.mark.slow
def test_a_sweep_flies_the_example_law_in_its_worker_processes(tmp_path, monkeypatch):
    """A grid over ``controller.position_law: [paper, consensus]`` on a local cluster: the worker process learns
    the law from ``FORMATION_LAWS`` (it inherits the environment), and each row is the run flown here."""
    import polars as pl

    from testbed.campaigns.dask_runs import VARYING_COLUMNS, fly_run, results_table
    from testbed.campaigns.sweep_file import expand, load_sweep
    from testbed.cli.main import main

    monkeypatch.setenv("FORMATION_LAWS", str(ROOT / "examples" / "consensus_law.py"))
    sweep = tmp_path / "laws.yaml"
    sweep.write_text(
        f"name: laws\nbase: {(ROOT / 'scenarios' / 'paper_diamond.yaml').as_posix()}\nplant: simplified\n"
        "seeds: 1\nset: {duration_s: 15.0}\ngrid:\n  controller.position_law: [paper, consensus]\n",
        encoding="utf-8",
    )
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "1"]) == 0
    table = pl.read_parquet(out / "results.parquet").sort("run")
    assert table["status"].to_list() == ["ok", "ok"]
    assert table["controller.position_law"].to_list() == ["paper", "consensus"]
    here = results_table([fly_run(run, logs=False)["row"] for run in expand(load_sweep(sweep))]).sort("run")
    keep = [c for c in table.columns if c not in VARYING_COLUMNS]
    assert table.select(keep).equals(here.select(keep))
