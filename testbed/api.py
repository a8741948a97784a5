"""The testbed from Python: the one import a notebook needs (docs/api.md walks the path).

Everything here but :func:`compare` and :func:`read_sweep` is re-exported from the stage that owns it; this
module adds no behaviour of its own.  The path, and what ``formation`` writes for each step:

1. :func:`load_scenario` (a YAML file -> :class:`~testbed.scenario.spec.Scenario`, every field checked);
2. :func:`plan_flight` (-> :class:`FlightPlan`: the formation planned once, the bounds derived, the pre-flight
   findings; ``formation check`` prints them), :func:`replan` to change its duration or seed;
3. :func:`fly` (a scenario or its file) or :func:`fly_plan` (a plan) on a plant -> :class:`FlightResult`: the
   log (``log.csv``), the typed :class:`FlightSummary` (``summary.json``, :meth:`FlightResult.to_json`), the
   :class:`Status` (the exit code, :attr:`FlightResult.exit_code`) and the figures (``plots/``,
   :meth:`FlightResult.plot`);
4. :func:`compare`: the same plan on both plants (``formation compare``; :func:`log_differences` gives its
   per-column RMS and max differences);
5. :func:`read_sweep`: a ``formation sweep``'s results table as a pandas DataFrame.

Units are SI throughout, named in the field (``min_separation_m``, ``thrust_n``, ``duration_s``).  Errors: a
scenario, a value or a plant that is refused raises :class:`ConfigError` with one line naming the field, the
value and what is allowed (``formation`` exits 2 on it; docs/errors.md).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from controller.errors import ConfigError
from fdm_bridge.registry import plant_names
from testbed.flight.result import Divergence, FlightResult, FlightSummary, Status
from testbed.flight.run import fly, fly_plan
from testbed.plan.flight_plan import FlightPlan, plan_flight, replan
from testbed.scenario.loading import load_scenario
from testbed.scenario.spec import Scenario
from testbed.studies.compare_plants import log_differences

__all__ = [
    "load_scenario",
    "plan_flight",
    "replan",
    "fly",
    "fly_plan",
    "compare",
    "read_sweep",
    "log_differences",
    "FlightPlan",
    "FlightResult",
    "FlightSummary",
    "Status",
    "Divergence",
    "ConfigError",
    "plant_names",
]

RESULTS_FILE = "results.parquet"
"""The sweep's table that :func:`read_sweep` reads (``formation sweep`` also writes it as ``results.csv``)."""


def compare(
    scenario: Scenario | str | os.PathLike[str],
    plants: Sequence[str] = ("simplified", "jsbsim"),
    duration_s: float | None = None,
) -> dict[str, FlightResult]:
    """Fly one plan on each of ``plants``: the flights ``formation compare`` flies, kept in memory.

    The scenario (a loaded :class:`~testbed.scenario.spec.Scenario` or its YAML file) is planned once
    (:func:`plan_flight`; with ``duration_s`` [s], :func:`replan` to that duration, checked as the field in a
    file) and the same :class:`FlightPlan` is flown on each plant with :func:`fly_plan`, its log kept in memory
    (nothing is written).  Each flight is the one ``fly(scenario, plant, duration_s=duration_s)`` flies: the
    same log, bit for bit.

    Args:
        scenario: the scenario, or the path of its YAML file.
        plants: distinct registered plant names (:func:`plant_names`), flown in this order.
        duration_s: the flights' duration [s], or None for the scenario's.

    Returns:
        ``{plant: FlightResult}`` in the order of ``plants``.  Each result's ``log`` has one row per follower
        per logged tick (``len(log) == n_followers * (logged ticks)``; columns: docs/log-format.md).  If a
        flight is interrupted (Ctrl-C, the kernel's interrupt), the plants after it are not flown and the
        dict holds the flights so far (the last with :attr:`Status.INTERRUPTED`).

    Raises:
        ConfigError: the scenario, ``duration_s`` or a plant name is refused (before anything flies), or a
            start cannot be trimmed on a plant.
    """
    plants = tuple(plants)
    known = plant_names()
    if not plants or len(set(plants)) != len(plants) or any(p not in known for p in plants):
        raise ConfigError(f"plants = {','.join(map(str, plants))!r}: must be distinct names out of {', '.join(known)}")
    if isinstance(scenario, Scenario):
        source = ""
    else:
        source = str(scenario)
        scenario = load_scenario(scenario)
    plan = plan_flight(scenario, source)
    if duration_s is not None:
        plan = replan(plan, "compare", duration_s=duration_s)
    results: dict[str, FlightResult] = {}
    for plant in plants:
        results[plant] = result = fly_plan(plan, plant, log_file=False)
        if result.status is Status.INTERRUPTED:
            break
    return results


def read_sweep(folder: str | os.PathLike[str]) -> pd.DataFrame:
    """A sweep's results table (``DIR/results.parquet``, written by ``formation sweep``) as a pandas DataFrame.

    One row per run in run order; columns ``run``, ``run_id``, ``cell``, ``seed``, ``plant``, one per grid path
    and per random draw's component, ``status`` (``ok``, ``diverged``, ``invalid``, ``error``, ``crashed``),
    ``reason``, every key of the run's ``summary.json`` flattened with ``.`` (units in the names, lists as JSON
    text), ``wall_s`` and ``worker`` (docs/campaigns.md, "What a sweep writes").  A value a run lacks (a refused
    run has no summary) is missing there: NaN in a float column, None or NA in the others.

    Args:
        folder: the sweep's output folder (``--out``, by default ``out/sweeps/<name>``), or the
            ``results.parquet`` file itself.

    Raises:
        FileNotFoundError: there is no ``results.parquet`` there.
    """
    path = Path(folder)
    if path.is_dir():
        path = path / RESULTS_FILE
    if not path.is_file():
        raise FileNotFoundError(
            f"{path}: no sweep results here (formation sweep SWEEP --out DIR writes DIR/{RESULTS_FILE})"
        )
    return pd.read_parquet(path)
