"""Sweep files (testbed/campaigns/sweep_file.py, testbed/scenario/field_paths.py): paths, expansion, draws and refusals.

No flight here: the runs are expanded and their scenarios loaded, nothing flies."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import norm

from controller.errors import ConfigError
from fdm_bridge.registry import plant_names
from testbed.campaigns.sweep_file import _scenario_mapping, expand, first_run, load_sweep
from testbed.cli.main import EXIT_BAD_INPUT, main
from testbed.scenario.field_paths import concrete_paths, get_value, parse_path, with_value

ROOT = Path(__file__).resolve().parents[4]
PAPER = (ROOT / "scenarios" / "paper_diamond.yaml").as_posix()


def _sweep(tmp_path: Path, body: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(f"name: t\nbase: {PAPER}\nplant: simplified\n{body}")
    return path


def test_paths_parse_and_refuse():
    p = parse_path("followers[1].slot_m[0]", "grid")
    assert p.steps == ("followers", 1, "slot_m", 0) and not p.has_wildcard
    assert parse_path("followers[*].position_m", "grid").has_wildcard
    for bad in ("", "a..b", ".a", "a.", "a[x]", "[0].a", "a[0]b", "a b", 3):
        with pytest.raises(ConfigError, match="field path"):
            parse_path(bad, "grid")


def test_paths_read_write_and_expand():
    data = {"followers": [{"position_m": [1.0, 2.0]}, {"position_m": [3.0, 4.0]}], "realism": None}
    paths = concrete_paths(parse_path("followers[*].position_m", "x"), data, "x")
    assert [p.text for p in paths] == ["followers[0].position_m", "followers[1].position_m"]
    assert get_value(data, paths[1], "x") == [3.0, 4.0]
    out = with_value(data, parse_path("realism.servo", "x"), False, "x")  # a null block becomes a mapping
    out = with_value(out, parse_path("disturbances.wind.turbulence.level", "x"), "light", "x")
    out = with_value(out, parse_path("followers[0].position_m[1]", "x"), -5.0, "x")
    assert out["realism"] == {"servo": False}
    assert out["disturbances"] == {"wind": {"turbulence": {"level": "light"}}}
    assert out["followers"][0]["position_m"] == [1.0, -5.0]
    assert data["followers"][0]["position_m"] == [1.0, 2.0] and data["realism"] is None  # the input is untouched
    with pytest.raises(ConfigError, match="index 2 is outside the list"):
        with_value(data, parse_path("followers[2].name", "x"), "a", "x")


def test_runs_are_cells_times_seeds_cell_major(tmp_path):
    sweep = load_sweep(
        _sweep(
            tmp_path,
            "seeds: 3\nfirst_seed: 5\nset: {duration_s: 5.0}\ngrid:\n"
            "  controller.position_law: [paper, backstepping]\n  plant: [simplified, jsbsim]\n",
        )
    )
    runs = expand(sweep)
    assert sweep.n_runs == len(runs) == 12
    assert [(r.cell, r.seed) for r in runs[:4]] == [(0, 5), (0, 6), (0, 7), (1, 5)]
    assert [r.index for r in runs] == list(range(12))
    assert [r.plant for r in runs[::3]] == ["simplified", "jsbsim", "simplified", "jsbsim"]
    assert [r.values["controller.position_law"] for r in runs[::3]] == ["paper", "paper", "backstepping"] * 1 + [
        "backstepping"
    ]
    for r in runs:
        assert r.plan.scenario.seed == r.seed and r.plan.scenario.duration_s == 5.0
        assert r.plan.scenario.controller.position_law == r.values["controller.position_law"]
    assert len({r.run_id for r in runs}) == 12  # a key per run
    assert [r.run_id for r in expand(sweep)] == [r.run_id for r in runs]  # and the same key every time
    assert [sweep.cell(c) for c in range(4)] == list(sweep.cells())  # cell k without the ones before it
    assert first_run(sweep).run_id == runs[0].run_id


def test_draws_are_per_seed_the_same_in_every_cell_and_inside_their_ranges(tmp_path):
    sweep = load_sweep(
        _sweep(
            tmp_path,
            "seeds: 4\ngrid:\n  controller.position_law: [paper, backstepping]\nrandom:\n"
            '  - {field: "followers[*].position_m", uniform: [-2.0, 2.0], add: true}\n'
            '  - {field: "followers[*].airspeed_mps", normal: [30.0, 1.0], range: [29.0, 31.0]}\n',
        )
    )
    runs = expand(sweep)
    by_seed = {}
    for r in runs:
        by_seed.setdefault(r.seed, []).append(r.drawn)
    for draws in by_seed.values():
        assert draws[0] == draws[1]  # paper and backstepping fly the same realisation
    assert by_seed[0] != by_seed[1]
    base = [(-8.0, -8.0), (-10.0, 4.0), (-12.0, 3.0), (-9.0, 12.0)]
    for r in runs:
        for i, f in enumerate(r.plan.scenario.followers):
            dx, dz = r.drawn[f"followers[{i}].position_m[0]"], r.drawn[f"followers[{i}].position_m[1]"]
            assert -2.0 <= dx <= 2.0 and -2.0 <= dz <= 2.0
            assert f.position_m == pytest.approx((base[i][0] + dx, base[i][1] + dz), abs=1e-12)
            assert 29.0 <= f.airspeed_mps <= 31.0 and f.airspeed_mps == r.drawn[f"followers[{i}].airspeed_mps"]


def test_the_draws_follow_their_distributions(tmp_path):
    """2000 seeds' draws against the closed forms: uniform on [-2, 2] has mean 0 and variance 16/12; the normal
    (30, 1) truncated to [29.5, 32] has mean mu + sigma (phi(a) - phi(b)) / (Phi(b) - Phi(a)) with a, b the
    standardised bounds.  Each sample mean is checked to 4 standard errors (sd / sqrt(2000)), the uniform's
    variance to 10 % (its sampling error is about 2.7 %)."""
    sweep = load_sweep(
        _sweep(
            tmp_path,
            "seeds: 1\nrandom:\n"
            '  - {field: "followers[0].slot_m", uniform: [-2.0, 2.0], add: true}\n'
            '  - {field: "followers[0].airspeed_mps", normal: [30.0, 1.0], range: [29.5, 32.0]}\n',
        )
    )
    n = 2000
    draws = [_scenario_mapping(sweep, (), seed)[1] for seed in range(n)]
    u = np.array([[d["followers[0].slot_m[0]"], d["followers[0].slot_m[1]"]] for d in draws]).ravel()
    v = np.array([d["followers[0].airspeed_mps"] for d in draws])
    sd_u = math.sqrt(16.0 / 12.0)
    assert abs(u.mean()) < 4 * sd_u / math.sqrt(u.size)
    assert u.var() == pytest.approx(16.0 / 12.0, rel=0.1)
    a, b = -0.5, 2.0
    Z = norm.cdf(b) - norm.cdf(a)
    mean = 30.0 + (norm.pdf(a) - norm.pdf(b)) / Z
    var = 1.0 + (a * norm.pdf(a) - b * norm.pdf(b)) / Z - ((norm.pdf(a) - norm.pdf(b)) / Z) ** 2
    assert v.min() >= 29.5 and v.max() <= 32.0
    assert abs(v.mean() - mean) < 4 * math.sqrt(var / n)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("seeds: 0\n", "seeds = 0: must be an integer in 1 .. 100000"),
        ("sedes: 3\n", "sedes"),
        ("grid:\n  disturbances.wind.turbulence.level: [light, extreme]\n", "disturbances.wind.turbulence.level"),
        ("grid:\n  controller.position_lwa: [paper]\n", "position_lwa"),
        ("grid:\n  controller.position_law: []\n", "grid.controller.position_law = []: must be a list of at least"),
        ("grid:\n  plant: [jsbsim, xplane]\n", f"grid.plant = 'xplane': must be one of {', '.join(plant_names())}"),
        ("grid:\n  seed: [1, 2]\n", "seeds are their own axis"),
        ("grid:\n  a..b: [1]\n", "must be a field path"),
        ("set: {duration_s: 5.0}\ngrid:\n  duration_s: [10.0, 20.0]\n", "overlaps set field 'duration_s'"),
        (
            'random:\n  - {field: "followers[*].airspeed_mps", normal: [30.0, 1.0]}\n',
            "normal needs range: [low, high]",
        ),
        ('random:\n  - {field: "followers[*].airspeed_mps", uniform: [31.0, 29.0]}\n', "low < high"),
        ('random:\n  - {field: "name", uniform: [0.0, 1.0], add: true}\n', "name has no number to add to"),
        (
            'grid:\n  followers[0].airspeed_mps: [30.0]\nrandom:\n  - {field: "followers[*].airspeed_mps",'
            " uniform: [29.0, 31.0]}\n",
            "overlaps grid field 'followers[0].airspeed_mps'",
        ),
        ('random:\n  - {field: "followers[*].airspeed_mps", uniform: [10.0, 31.0]}\n', "airspeed_mps = 10"),
        ("metrics: [no_such_column]\n", "metrics = 'no_such_column': is not a column of the results table"),
        ("metrics: [conditions.shape_error_rms]\n", "the metrics are plant, duration_s,"),
        ("grid:\n  envelope.airspeed_max_mps: [50, 50.0]\n", "= 50.0: is the same scenario as 50 once resolved"),
        ("grid:\n  envelope.airspeed_max_mps: [50, 50]\n", "each value at most once"),
        (
            "grid:\n  graph: [null, {pinned: [1], edges: [[1, 2], [2, 3], [3, 4]]}]\n",
            "is the same scenario as None once resolved",
        ),
        ("grid:\n  disturbances.wind.steady_mps: [[1.0, 0.0], [0.0, 1.0, 2.0]]\n", "steady_mps"),
    ],
)
def test_bad_sweeps_are_refused_in_one_line(tmp_path, capsys, body, message):
    path = _sweep(tmp_path, body)
    with pytest.raises(ConfigError) as info:
        load_sweep(path)
    assert message in str(info.value) and "\n" not in str(info.value)
    code = main(["sweep", str(path), "--dry-run"])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_a_draw_that_makes_a_run_invalid_is_that_runs_error(tmp_path):
    """log_rate_hz must divide control_hz (100 Hz): both ends of [25, 50] do, the draws between them do not.
    The checks of load_sweep pass (they load the range ends); each run's refusal is carried in its RunSpec (it
    becomes a row with that reason), not raised."""
    path = _sweep(tmp_path, "seeds: 5\nrandom:\n  - {field: log_rate_hz, uniform: [25.0, 50.0]}\n")
    runs = expand(load_sweep(path))
    assert len(runs) == 5
    for r in runs:
        assert r.plan is None and r.run_id and r.error is not None
        assert "log_rate_hz" in r.error and "\n" not in r.error
    assert len({r.run_id for r in runs}) == 5


def test_a_report_folder_that_cannot_be_is_refused_before_anything_flies(tmp_path, capsys):
    path = _sweep(tmp_path, "seeds: 2\n")
    blocker = tmp_path / "a_file"
    blocker.write_text("", encoding="utf-8")
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--report", str(blocker / "report")])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT
    assert err.count("\n") == 1 and "--report" in err and "not a folder" in err and "Traceback" not in err
    assert not any((tmp_path / "out" / "runs").iterdir())


@pytest.mark.parametrize(
    "name", ["../escape", "a/b", "/abs/path", "..", ".", "a\\b", "tab\tin", " padded", "x" * 201, "nul\u0000"]
)
def test_a_name_that_is_not_one_folder_is_refused(tmp_path, capsys, name):
    """``name`` names out/sweeps/<name>: a path in it would write outside out/sweeps/ (or into another sweep's)."""
    path = tmp_path / "s.yaml"
    path.write_text(f"name: {json.dumps(name)}\nbase: {PAPER}\nplant: simplified\n")
    code = main(["sweep", str(path), "--dry-run"])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT
    assert err.count("\n") == 1 and "name = " in err and "must be a plain folder name" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists() and not Path("out/sweeps").resolve().parent.joinpath("escape").exists()


def test_grid_values_that_are_lists_or_mappings_get_a_column_of_json_text(tmp_path):
    """A vector, a whole block, or null beside a block: the column holds each value's JSON text (keys sorted),
    null stays null; an axis of plain numbers keeps its numbers."""
    sweep = load_sweep(
        _sweep(
            tmp_path,
            "grid:\n  disturbances.wind.steady_mps: [[1.0, 0.0], [0.0, 1.0]]\n"
            "  controller.law_params: [null]\n  realism: [null, {servo: false, stall: false}]\n"
            "  envelope.airspeed_max_mps: [50, 45.5]\n",
        )
    )
    runs = expand(sweep)
    assert len(runs) == 8
    wind = [r.values["disturbances.wind.steady_mps"] for r in runs]
    assert wind == ["[1.0,0.0]"] * 4 + ["[0.0,1.0]"] * 4
    assert [r.values["realism"] for r in runs[:4]] == [None, None, '{"servo":false,"stall":false}'] * 1 + [
        '{"servo":false,"stall":false}'
    ]
    assert [r.values["envelope.airspeed_max_mps"] for r in runs[:2]] == [50, 45.5]
    assert runs[4].plan.scenario.disturbances.wind.steady_mps == (0.0, 1.0)


def test_runs_of_one_key_are_one_run(tmp_path):
    """Two cells that resolve to one scenario (here an axis built past load's check, with 50 and 50.0) are one
    run: the later is left out of the runs, so it is flown once and has one row."""
    import dataclasses

    from testbed.campaigns.sweep_file import Axis

    sweep = load_sweep(_sweep(tmp_path, "seeds: 2\ngrid:\n  envelope.airspeed_max_mps: [50, 49.0]\n"))
    twice = dataclasses.replace(sweep, axes=(Axis(sweep.axes[0].path, (50, 50.0, 49.0)),))
    runs = expand(twice)
    assert twice.n_runs == 6 and [r.index for r in runs] == [0, 1, 4, 5]
    assert len({r.run_id for r in runs}) == 4
    assert [r.run_id for r in runs] == [r.run_id for r in expand(sweep)]


def test_big_grids_are_counted_not_enumerated(tmp_path, monkeypatch):
    """10^9 cells are refused from their count (a product of the axes' lengths: no cell is built, no scenario
    loaded), as are more than MAX_GRID_VALUES values; 10^5 cells (5 axes of 10 values) load by checking each
    value once: 46 scenario loads (1 + 5 x 9), not 10^5, and the dry run plans its first run only.  Loads are
    counted by wrapping the loader; the times bound what is counted (generous for a loaded 2-core machine)."""
    import time

    from testbed.campaigns import sweep_file

    def axes(n_axes: int, n_values: int) -> str:
        fields = [
            "envelope.airspeed_max_mps",
            "envelope.alpha_max_rad",
            "collision_radius_m",
            "convergence_threshold_m",
            "avoidance_fraction",
            *(f"followers[{i}].airspeed_mps" for i in range(4)),
        ]
        bases = [45.0, 0.3, 0.9, 0.4, 0.4, 30.0, 30.0, 30.0, 30.0]
        return "".join(
            f"  {fields[i]}: [{', '.join(f'{bases[i] + 0.001 * j:.3f}' for j in range(n_values))}]\n"
            for i in range(n_axes)
        )  # fmt: skip

    loads = []
    real = sweep_file._load
    monkeypatch.setattr(sweep_file, "_load", lambda *a: loads.append(1) or real(*a))
    t = time.perf_counter()
    with pytest.raises(ConfigError, match=r"10 x 10 x 10 x 10 x 10 x 10 x 10 x 10 x 10 cells x 1 seeds"):
        load_sweep(_sweep(tmp_path, "grid:\n" + axes(9, 10), "huge.yaml"))
    with pytest.raises(ConfigError, match=r"grid = '10001 values': the axes may list at most 10000 values"):
        load_sweep(_sweep(tmp_path, "grid:\n" + axes(1, 10001), "long.yaml"))
    assert loads == [] and time.perf_counter() - t < 5.0
    sweep = load_sweep(_sweep(tmp_path, "set: {duration_s: 2.0}\ngrid:\n" + axes(5, 10), "big.yaml"))
    assert sweep.n_runs == 100_000 and len(loads) == 46
    assert sweep.flight_s == pytest.approx(2.0 * 100_000)  # every cell's duration, counted as a product
    assert sweep.cell(99_999) == tuple(a.values[-1] for a in sweep.axes)
    loads.clear()
    assert first_run(sweep).index == 0 and len(loads) == 1


def test_a_duration_axis_scales_the_estimate_by_its_values(tmp_path):
    """flight_s = the duration axis's values summed, times the other axes' cells: (2 + 3 + 5) s x 2 cells."""
    sweep = load_sweep(
        _sweep(tmp_path, "grid:\n  duration_s: [2, 3.0, 5]\n  controller.position_law: [paper, backstepping]\n")
    )
    assert sweep.flight_s == pytest.approx(20.0, abs=1e-12)


def test_values_valid_alone_but_not_together_make_invalid_runs(tmp_path):
    """Each value is checked in the first cell; a combination the schema refuses (a log rate above the control
    rate: 100 Hz of log at 50 Hz of control) is that run's row, status invalid, with the one line as its reason."""
    sweep = load_sweep(_sweep(tmp_path, "grid:\n  rates.control_hz: [100.0, 50.0]\n  log_rate_hz: [50.0, 100.0]\n"))
    runs = expand(sweep)
    assert [r.error is None for r in runs] == [True, True, True, False]
    assert "log_rate_hz" in runs[3].error and "\n" not in runs[3].error


def test_an_interruption_while_the_sweep_is_checked_is_one_line(tmp_path, capsys, monkeypatch):
    """SIGTERM (raised as the loop's interruption) while the sweep file is being checked: exit 143, one line
    saying nothing was written, and nothing was."""
    import signal

    from testbed.campaigns import sweep_file
    from testbed.flight.interrupts import Interrupted

    def stopped(path):
        raise Interrupted(signal.SIGTERM)

    monkeypatch.setattr(sweep_file, "load_sweep", stopped)
    code = main(["sweep", str(_sweep(tmp_path, "")), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 143 and err.count("\n") == 1 and "interrupted by SIGTERM while checking" in err
    assert "nothing was written" in err and not (tmp_path / "out").exists()
