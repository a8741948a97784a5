"""Fuzzing the command line: random and mutated scenario files, command-line arguments and logs.

Every example runs ``testbed.cli.main.main`` in this process.  The property: it returns one of the documented exit
codes (docs/errors.md), a refusal (exit 2 or 3) is one line on stderr, and no exception escapes ``main`` (an
escaping exception is what prints a traceback; here it fails the test).  Commands that would fly or bench for
long are given one argument that must be refused, so every example stays short; ``check``, ``trim`` and
``analyze`` run on whatever the example gives them.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from testbed.cli.main import main

ROOT = Path(__file__).resolve().parents[4]
PAPER_TEXT = (ROOT / "scenarios" / "paper_diamond.yaml").read_text()
SMALL = """name: small
duration_s: 2.0
followers:
  - {position_m: [-8.0, -8.0], slot_m: [2.5, -5.0]}
  - {position_m: [-10.0, 4.0], slot_m: [2.5, 5.0], airspeed_mps: 31.0}
"""
NUMBER = re.compile(r"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")
DOCUMENTED = {0, 1, 2, 3}
SETTINGS = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    derandomize=True,  # the same examples on every run: a failure is reproducible from the suite
)

JUNK = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**400), max_value=10**400).map(str),
    st.sampled_from(
        [
            "nan",
            ".nan",
            ".inf",
            "-.inf",
            "~",
            "null",
            "true",
            "[]",
            "{}",
            "''",
            "x",
            "1e308",
            "1.0e+308",
            "-1.0e+308",
            "-0",
            "[1, 2, 3]",
            "0x1F",
            "1_000",
            "{a: 1}",
            "&a 1",
            "*a",
            "!!binary aGk=",
            "- 1",
            '"\\u0000"',
            "9" * 5000,
        ]
    ),
    st.text(max_size=12),
)


def run_cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse's refusals
            code = exc.code if isinstance(exc.code, int) else 2
    return code, err.getvalue()


def assert_documented(code: int, err: str) -> None:
    assert code in DOCUMENTED, (code, err)
    assert "Traceback" not in err
    if code in (2, 3):
        lines = [line for line in err.splitlines() if line and not line.startswith("formation preflight:")]
        assert len(lines) == 1, err


@st.composite
def mutated_text(draw, bases: tuple[str, ...]) -> str:
    text = draw(st.sampled_from(bases))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["number", "number", "delete", "duplicate", "insert", "truncate", "indent"]))
        lines = text.splitlines(keepends=True) or [""]
        if op == "number":
            found = list(NUMBER.finditer(text))
            if found:
                m = draw(st.sampled_from(found))
                text = text[: m.start()] + draw(JUNK) + text[m.end() :]
        elif op == "delete":
            del lines[draw(st.integers(0, len(lines) - 1))]
            text = "".join(lines)
        elif op == "duplicate":
            i = draw(st.integers(0, len(lines) - 1))
            text = "".join([*lines[: i + 1], lines[i], *lines[i + 1 :]])
        elif op == "insert":
            i = draw(st.integers(0, len(text)))
            text = text[:i] + draw(st.one_of(JUNK, st.text(max_size=30))) + text[i:]
        elif op == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
        else:
            i = draw(st.integers(0, len(lines) - 1))
            text = "".join([*lines[:i], "  " + lines[i], *lines[i + 1 :]])
    return text


@SETTINGS
@given(text=mutated_text((PAPER_TEXT, SMALL)))
def test_mutated_scenario_files(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("fuzz") / "scenario.yaml"
    path.write_bytes(text.encode("utf-8", errors="replace"))
    assert_documented(*run_cli(["check", path]))


FLAGS = {
    "trim": ["--airspeed", "--altitude", "--gamma-deg", "--plant"],
    "check": [],
    "analyze": ["--out", "--collision-radius", "--convergence-threshold", "--no-plots"],
}
LONG = {  # commands that fly or bench: one argument each example must refuse
    "run": ["--plant", "--duration", "--seed", "--workers", "--out"],
    "compare": ["--duration", "--seed", "--plants", "--out"],
    "response": ["--amplitude", "--airspeed", "--duration", "--plant", "--realism"],
    "suite": ["--plant", "--workers"],
    "report": ["--plant"],
    "bench": ["--json"],
}
REFUSED = {  # an argument (and value) that command must refuse before any work
    "run": ["--duration", "-1"],
    "compare": ["--plants", "jsbsim"],
    "response": ["--duration", "nan"],
    "suite": ["--workers", "0"],
    "report": ["--plant", "mars"],
    "bench": ["--json", "/"],
}


@st.composite
def arguments(draw, tmp: Path) -> list[str]:
    paths = [str(tmp / "missing.yaml"), str(tmp), "/dev/null", "/dev/zero", str(tmp / "s.yaml"), str(tmp / "log.csv")]
    command = draw(st.sampled_from([*FLAGS, *LONG, "fly", ""]))
    argv = [command]
    if command in ("check", "run", "compare") and draw(st.booleans()):
        argv.append(draw(st.sampled_from(paths)))
    if command == "analyze":
        argv.append(draw(st.sampled_from(paths)))
    flags = FLAGS.get(command, LONG.get(command, []))
    for _ in range(draw(st.integers(0, 4))):
        if flags and draw(st.booleans()):
            argv.append(draw(st.sampled_from(flags)))
        argv.append(draw(st.one_of(JUNK, st.sampled_from(paths), st.sampled_from(["jsbsim", "simplified", "both"]))))
    if command in LONG:
        argv += REFUSED[command]
    return argv


@SETTINGS
@given(data=st.data())
def test_random_command_lines(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("args")
    (tmp / "s.yaml").write_text(SMALL)
    (tmp / "log.csv").write_text("t,uav\n0,1\n")
    argv = data.draw(arguments(tmp))
    here = os.getcwd()
    os.chdir(tmp)  # a drawn "--out both" creates its folder: in the example's folder, not in the checkout
    try:
        code, err = run_cli(argv)
    finally:
        os.chdir(here)
    assert_documented(code, err)
    if argv[0] in LONG:
        assert code == 2, (argv, err)


@pytest.fixture(scope="module")
def a_log(tmp_path_factory) -> str:
    out = tmp_path_factory.mktemp("log")
    (out / "s.yaml").write_text(SMALL.replace("duration_s: 2.0", "duration_s: 1.0"))
    code, err = run_cli(["run", out / "s.yaml", "--plant", "simplified", "--no-plots", "--out", out / "run"])
    assert code == 0, err
    return (out / "run" / "log.csv").read_text()


@SETTINGS
@given(data=st.data())
def test_mutated_logs(tmp_path_factory, a_log, data):
    text = data.draw(mutated_text((a_log[:20_000],)))
    folder = tmp_path_factory.mktemp("mutated")
    (folder / "log.csv").write_bytes(text.encode("utf-8", errors="replace"))
    code, err = run_cli(["analyze", folder / "log.csv", "--no-plots", "--out", folder / "analysis"])
    assert_documented(code, err)
    assert code in (0, 2)


@SETTINGS
@given(data=st.data())
def test_mutated_logs_replayed(tmp_path_factory, a_log, data):
    """``export`` of a mutated log (the uav column, positions, times): a recording or one line, never a traceback;
    nothing but a whole recording is left under its name."""
    text = data.draw(mutated_text((a_log[:20_000],)))
    folder = tmp_path_factory.mktemp("replayed")
    (folder / "log.csv").write_bytes(text.encode("utf-8", errors="replace"))
    code, err = run_cli(["export", folder / "log.csv", "--out", folder / "flight.txt.acmi"])
    assert_documented(code, err)
    assert code in (0, 2)
    assert (folder / "flight.txt.acmi").exists() == (code == 0)
    assert not list(folder.glob(".*.tmp-*"))


def _schema_fields() -> list[tuple[str, object]]:
    from testbed.scenario.schema import leaf_paths
    from testbed.scenario.spec import Scenario

    return leaf_paths(Scenario)


FIELDS = _schema_fields()


def _defaults() -> dict:
    from testbed.scenario.loading import load_scenario
    from testbed.scenario.schema import to_plain

    return to_plain(load_scenario(ROOT / "scenarios" / "paper_diamond.yaml"))


DEFAULTS = _defaults()


def _default_of(path: str):
    """The paper scenario's resolved value at ``path`` (None where it has none)."""
    from testbed.scenario.field_paths import get_value, parse_path

    try:
        return get_value(DEFAULTS, parse_path(path, "fuzz"), "fuzz")
    except Exception:  # noqa: BLE001  (an index past the list: no default)
        return None


def _near(value) -> st.SearchStrategy:
    """``value`` itself or, for a number, a few percent off it (mostly valid: the success path is fuzzed too)."""
    if isinstance(value, float):
        return st.one_of(st.just(value), st.floats(-0.05, 0.05).map(lambda u: value * (1.0 + u)))
    return st.just(value)


WRONG = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.floats(allow_nan=False, allow_infinity=False, width=32),
    st.text(max_size=6),
    st.lists(st.floats(-50, 50, allow_nan=False), max_size=3),
    st.dictionaries(st.sampled_from(["level", "steady_mps", "x"]), st.integers(-3, 3), max_size=2),
)


def _values_of(tp) -> st.SearchStrategy:
    """Values of the annotation ``tp`` (the right type, near what a scenario holds), or any value (the wrong type:
    the loader must refuse it in one line)."""
    import typing

    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is float:
        right: st.SearchStrategy = st.one_of(st.floats(-100, 1000, allow_nan=False), st.integers(-5, 500))
    elif tp is int:
        right = st.integers(-2, 100)
    elif tp is bool:
        right = st.booleans()
    elif tp is str:
        right = st.text(max_size=8)
    elif origin is typing.Literal:
        right = st.sampled_from(list(args))
    elif origin is tuple:
        inner = args[0] if args else float
        n = st.integers(1, 4) if len(args) == 2 and args[1] is Ellipsis else st.just(len(args))
        right = n.flatmap(lambda k: st.lists(_values_of(inner), min_size=k, max_size=k))
    elif args:  # X | None and other unions
        right = st.one_of(*(st.none() if a is type(None) else _values_of(a) for a in args))
    else:
        right = WRONG
    return st.one_of(right, right, right, WRONG)


@st.composite
def sweep_files(draw) -> dict:
    """A sweep file over real field paths of the scenario schema: a grid of 0 to 3 axes of 1 to 3 values of the
    field's type or another, maybe a random draw, seeds and first_seed (in range or not), maybe a metric."""
    hostile = draw(st.booleans())  # else every top-level field valid: the grid and the draws are what varies

    def pick(good, *bad):
        return draw(st.one_of(st.just(good), *bad)) if hostile else good

    doc: dict = {"name": pick("fz", st.sampled_from(["../up", "", "/abs", "a/b"])), "base": "base.yaml"}
    doc["plant"] = pick("simplified", st.sampled_from(["jsbsim", "xplane"]))
    doc["set"] = {"duration_s": 0.5}
    grid: dict = {}
    for _ in range(draw(st.integers(0, 3))):
        path, tp = draw(st.sampled_from(FIELDS))
        path = path.replace("[]", f"[{draw(st.integers(0, 4))}]")
        near = _near(_default_of(path))
        values = st.one_of(_values_of(tp), near, near) if hostile else st.one_of(near, near, _values_of(tp))
        grid[path] = draw(st.lists(values, min_size=1, max_size=3, unique_by=repr))
    if draw(st.booleans()):
        plants = ["jsbsim", "simplified", "mars"] if hostile else ["jsbsim", "simplified"]
        grid["plant"] = draw(st.lists(st.sampled_from(plants), min_size=1, max_size=2, unique=True))
    doc["grid"] = grid
    if draw(st.booleans()):
        path, _ = draw(st.sampled_from([f for f in FIELDS if f[1] is float]))
        low = draw(st.one_of(st.floats(-5, 5, allow_nan=False), st.just(-0.01)))
        doc["random"] = [
            {
                "field": path.replace("[]", "[*]"),
                "uniform": [low, low + draw(st.one_of(st.floats(-1, 2, allow_nan=False), st.just(0.02)))],
                "add": draw(st.booleans()),
            }
        ]
    doc["seeds"] = pick(draw(st.integers(1, 4)), st.integers(-1, 0), st.integers(10**5, 10**6), WRONG)
    doc["first_seed"] = pick(draw(st.integers(0, 10)), st.integers(-3, -1), WRONG)
    doc["metrics"] = [
        pick(draw(st.sampled_from(["min_separation_m", "conditions.shape_error_rms_m"])), st.just("nope"))
    ]
    return doc


@settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    derandomize=True,
)
@given(doc=sweep_files())
def test_sweep_files_from_the_schema_load_or_are_refused_in_one_line(tmp_path_factory, doc):
    """``formation sweep --dry-run`` on each: it loads (exit 0) or gives exactly one line (exit 2), never a
    traceback.  Nothing flies: the estimate, which would fly the first run, is replaced by a stub that only
    checks it was given a planned run (or none)."""
    import yaml

    from testbed.campaigns import dask_runs
    from testbed.campaigns.sweep_file import RunSpec

    folder = tmp_path_factory.mktemp("sweepfuzz")
    (folder / "base.yaml").write_text(PAPER_TEXT)
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))

    def estimate(first, flight_s, seeds, workers):
        assert first is None or (isinstance(first, RunSpec) and first.plan is not None)
        assert flight_s > 0 and seeds >= 1
        return 0.0, "not flown"

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(dask_runs, "estimate_wall_s", estimate)
        mp.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
        code, err = run_cli(["sweep", path, "--dry-run"])
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err
    if code == 2:
        assert err.count("\n") == 1 and err.startswith("formation sweep: error: "), err
