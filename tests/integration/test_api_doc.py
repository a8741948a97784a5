"""docs/api.md runs as written: its Python blocks, in order, in one namespace, from a temporary working folder.

The doc reads ``scenarios/`` from the repository's top folder; here its one such path is made absolute and
everything it writes (``out/notebook/...``) lands in the temporary folder.  The sweep it runs is a
``formation`` process: PYTHONPATH puts this checkout first, so that process flies this code too.  What the
blocks give is checked against what they stand for: the summaries against the logs, the doc's RMS against
``formation compare``'s, the in-memory flight against the one written to disk, the sweep's table against its
rows on disk.  Both plants fly 20 s and the sweep two JSBSim runs of 3 s; README's example (both plants, 20 s,
the figures) runs too.  The two tests took 9.3 s of CPU together (the sweep's process included), the kernels
cached.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from testbed.api import Status
from testbed.studies.compare_plants import log_differences

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "api.md"
RELATIVE = 'Path("scenarios/'


def doc_blocks() -> list[str]:
    """The doc's ```python blocks, in order, with its path into scenarios/ made absolute."""
    blocks = re.findall(r"^```python\n(.*?)^```$", DOC.read_text(encoding="utf-8"), flags=re.S | re.M)
    assert sum(b.count(RELATIVE) for b in blocks) == 1, "the doc names scenarios/ once, as Path(...)"
    return [b.replace(RELATIVE, f'Path("{(ROOT / "scenarios").as_posix()}/') for b in blocks]


def convergence_from_log(log: pd.DataFrame, threshold_m: float) -> float | None:
    """The first logged t from which every follower's |(e_x, e_z)| <= threshold_m to the end (None if never)."""
    ok = (np.hypot(log.e_x, log.e_z) <= threshold_m).groupby(log.t).all()
    bad = ok.index[~ok.to_numpy()]
    if len(bad) == 0:
        return float(ok.index[0])
    after = ok.index[ok.index > bad.max()]
    return float(after[0]) if len(after) else None


def test_the_notebook_path_runs_as_documented(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # the doc's mkdtemp() lands here too
    ns: dict = {"__name__": "api_doc"}
    for k, block in enumerate(doc_blocks()):
        exec(compile(block, f"{DOC} block {k + 1}", "exec"), ns)
    out = capsys.readouterr().out

    # 1-2: the scenario and its plan; cut to 10 s the plan is risky by its transit time, as the doc says.
    scenario, plan, short = ns["scenario"], ns["plan"], ns["short"]
    assert scenario.name == "paper_diamond" and scenario.n == 4
    assert plan.feasible and plan.verdict in out
    assert not short.feasible and [f.code for f in short.risky] == ["transit"]
    assert short.formation is plan.formation and short.scenario.duration_s == 10.0

    # 3: both plants, one plan, 20 s each, every tick logged (4 followers x 50 Hz x 20 s, both ends).
    results = ns["results"]
    assert list(results) == ["simplified", "jsbsim"]
    assert results["simplified"].plan is results["jsbsim"].plan
    for plant, r in results.items():
        assert r.status is Status.COMPLETED and r.exit_code == 0 and r.plant == plant
        assert r.summary.plant == plant and r.summary.duration_s == pytest.approx(20.0, abs=1e-9)
        assert len(r.log) == 4 * 1001 and r.log.groupby("uav").size().tolist() == [1001] * 4

    # 4: the figures are the summaries', and the summaries agree with the logs.  The closest approach is at the
    # start: followers 2 and 3 at (-10, 4) and (-12, 3) m, sqrt(5) m apart (JSBSim places its start through
    # geodetic coordinates and back: 1e-6 m is a thousand times the 1e-10 m round trip seen).
    figures = ns["figures"]
    assert list(figures.columns) == ["simplified", "jsbsim"]
    starts = np.array([f.position_m for f in scenario.followers])
    closest = min(np.hypot(*(starts[i] - starts[j])) for i in range(4) for j in range(i + 1, 4))
    for plant, r in results.items():
        s = r.summary
        assert figures[plant]["min_separation_m"] == s.min_separation_m
        assert figures[plant]["final_position_error_m"] == s.final_position_error_m
        assert s.min_separation_m == pytest.approx(closest, abs=1e-6) and s.min_separation_time_s == 0.0
        assert s.convergence_time_s == convergence_from_log(r.log, scenario.convergence_threshold_m)
        assert s.converged and figures[plant]["convergence_time_s"] == s.convergence_time_s
    # The doc's RMS (pandas, merged frames) is formation compare's (numpy): the same mean of squares, summed in
    # another order, so equal to rounding (1e-12 relative).  Equal rows per follower: the RMS of the per-UAV RMS
    # is the RMS.  "Within centimetres": below 0.1 m.
    rms_m, per_uav, differences = ns["rms_m"], ns["per_uav"], ns["differences"]
    reference = log_differences(results["jsbsim"].log, results["simplified"].log)
    assert differences == reference
    for column in ("x", "z"):
        assert rms_m[column] == pytest.approx(reference[column]["rms"], rel=1e-12)
        assert 0.0 < rms_m[column] < 0.1
    assert per_uav.index.tolist() == [1, 2, 3, 4]
    assert math.sqrt(float((per_uav**2).mean())) == pytest.approx(rms_m["z"], rel=1e-12)

    # 5: the six figures of formation run.
    paths = ns["paths"]
    assert [p.resolve().parent for p in paths] == [tmp_path / "out" / "notebook" / "plots"] * 6
    assert all(p.suffix == ".png" and p.stat().st_size > 10_000 for p in paths)

    # 6: fly with out_dir writes formation run's files, and the flight is compare's in-memory one, bit for bit;
    # to_json is summary.json but its file list.
    flown = ns["flown"]
    assert flown.out_dir.resolve() == tmp_path / "out" / "notebook" / "jsbsim"
    assert {"log.csv", "summary.json", "scenario.resolved.yaml"} <= {p.name for p in flown.out_dir.iterdir()}
    pd.testing.assert_frame_equal(flown.log, results["jsbsim"].log, check_exact=True)
    on_disk = json.loads((flown.out_dir / "summary.json").read_text())
    assert {k: v for k, v in on_disk.items() if k != "files"} == json.loads(flown.to_json())
    assert "['files']\nStatus.COMPLETED 0 None" in out
    stopped = ns["stopped"]
    assert stopped.status is Status.DIVERGED and stopped.exit_code == 1
    assert stopped.divergence is not None and "airspeed above 32 m/s" in stopped.divergence.reason
    assert stopped.summary.divergence == stopped.divergence and stopped.summary.diverged
    assert 0.0 < stopped.log.t.max() <= stopped.divergence.time_s < 20.0
    assert ns["api"].plan_flight(ns["tight"]).feasible  # the doc: the pre-flight check does not foresee it

    # 7: the sweep's table: two JSBSim runs of 3 s, seeds 0 and 1, each row the run's row.json on disk; the draw
    # columns hold the jitter (at most 1 m per component) that the run's resolved scenario added to the base's start.
    table = ns["table"]
    assert isinstance(table, pd.DataFrame) and len(table) == 2
    expected = ["run", "run_id", "cell", "seed", "plant", "status", "reason", "min_separation_m", "wall_s", "worker"]
    assert set(expected) <= set(table.columns)
    assert table.seed.tolist() == [0, 1] and set(table.plant) == {"jsbsim"} and set(table.status) == {"ok"}
    assert table.duration_s.tolist() == [3.0, 3.0]
    assert ns["work"].parent == tmp_path
    for _, row in table.iterrows():
        written = json.loads((ns["work"] / "out" / "runs" / row.run_id / "row.json").read_text())
        assert list(written) == list(table.columns)
        for column, value in written.items():
            assert pd.isna(row[column]) if value is None else row[column] == value, column
        flew = ns["api"].load_scenario(ns["work"] / "out" / "runs" / row.run_id / "scenario.resolved.yaml")
        for i, start in enumerate(starts):
            draw = np.array([row[f"followers[{i}].position_m[{j}]"] for j in (0, 1)])
            assert np.all(np.abs(draw) <= 1.0)
            # base + draw, one double sum written to YAML by repr and read back: 1e-12 m covers a summation order
            assert flew.followers[i].position_m == pytest.approx(start + draw, abs=1e-12)
    assert "2 of 2 runs in the table (ok 2)" in out


def test_the_readme_example_runs(tmp_path, monkeypatch, capsys):
    """README's "From Python (notebooks)" block, from a temporary folder (its scenario path made absolute)."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## From Python (notebooks)\n", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"^```python\n(.*?)^```$", section, flags=re.S | re.M)
    assert block.count('"scenarios/') == 1
    monkeypatch.chdir(tmp_path)
    ns: dict = {"__name__": "readme"}
    exec(compile(block.replace('"scenarios/', f'"{(ROOT / "scenarios").as_posix()}/'), "README.md", "exec"), ns)
    results = ns["results"]
    assert list(results) == ["simplified", "jsbsim"]
    lines = capsys.readouterr().out.splitlines()
    for line, (plant, r) in zip(lines, results.items(), strict=True):
        assert r.status is Status.COMPLETED and line.startswith(f"{plant} Status.COMPLETED ")
        assert line.endswith(f" {len(r.log)}") and len(r.log) == 4 * 1001
    assert len(list((tmp_path / "out" / "notebook" / "plots").glob("*.png"))) == 6
