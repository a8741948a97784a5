"""Recompute a run's summary and plots from its log.csv alone (also a log of an earlier version,
as long as it has the columns the metrics need, docs/log-format.md)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pandas as pd

from controller.errors import ConfigError
from testbed.files.log_csv import read_csv_log
from testbed.files.reading import check_input_file, printable, read_input_text, read_yaml_file
from testbed.files.writing import clear_previous_run, output_error, prepare_output_dir, run_files, write_json_atomic

REQUIRED = ("t", "uav", "x", "z", "e_x", "e_z", "b_x", "b_z", "c", "thrust_cmd_n", "elevator_cmd_rad")


MAX_LOG_BYTES = 20_000_000_000
"""Largest log read [bytes] (a 256-follower, 600 s flight at 50 Hz is about 15 GB)."""
MAX_SIDE_BYTES = 4_000_000
"""Largest summary.json or scenario.resolved.yaml read beside a log [bytes]."""


def read_log(path: Path, required: tuple[str, ...] = REQUIRED, needed_by: str = "") -> pd.DataFrame:
    """The log at ``path``; one :class:`ConfigError` line if it is not a readable log with the ``required``
    numeric columns and at least one row (``needed_by`` names who needs the columns in that line, e.g.
    ``"formation export"``)."""
    check_input_file(path, "log", MAX_LOG_BYTES)
    try:
        log = read_csv_log(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError, OverflowError) as exc:
        raise ConfigError(f"log = {str(path)!r}: not a log CSV file ({type(exc).__name__})") from None
    missing = [c for c in required if c not in log.columns]
    if missing:
        by = f"; {needed_by} needs {', '.join(required)}" if needed_by else ""
        raise ConfigError(f"log = {str(path)!r}: missing columns {', '.join(missing)}{by} (see docs/log-format.md)")
    if len(log) == 0:  # before the types: a header alone reads as text columns
        raise ConfigError(f"log = {str(path)!r}: has no rows, only a header (see docs/log-format.md)")
    bad = [c for c in required if not pd.api.types.is_numeric_dtype(log[c])]
    if bad:
        raise ConfigError(f"log = {str(path)!r}: columns {', '.join(bad)} are not numeric (see docs/log-format.md)")
    return log


def _side_file(path: Path, kind: str) -> dict:
    """A file beside the log that the summary reads from: {} when absent; a mapping, or one ConfigError line."""
    if not os.path.lexists(path):
        return {}
    if kind == "yaml":
        data = read_yaml_file(path, "file beside the log", MAX_SIDE_BYTES)
    else:
        text = read_input_text(path, "file beside the log", MAX_SIDE_BYTES)
        try:
            data = json.loads(text)
        except ValueError as exc:
            raise ConfigError(f"{printable(path)}: not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{printable(path)}: must hold one mapping, not {type(data).__name__}")
    return data


def _number(source: Path, data: dict, key: str, default: float) -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise ConfigError(f"{source}: {key} = {value!r}: must be a finite number")
    return float(value)


def analyze_log(
    path: Path,
    out_dir: Path | None = None,
    *,
    plots: bool = True,
    collision_radius_m: float | None = None,
    convergence_threshold_m: float | None = None,
) -> dict:
    """Summary of ``path`` (written to ``out_dir/summary.json``, default ``<log folder>/analysis``)."""
    from testbed.analysis.metrics import summarize

    log = read_log(path)
    folder = path.parent
    resolved = folder / "scenario.resolved.yaml"
    meta = _side_file(resolved, "yaml")
    previous_path = folder / "summary.json"
    previous = _side_file(previous_path, "json")
    radius = (
        collision_radius_m if collision_radius_m is not None else _number(resolved, meta, "collision_radius_m", 1.0)
    )
    threshold = (
        convergence_threshold_m
        if convergence_threshold_m is not None
        else _number(resolved, meta, "convergence_threshold_m", 0.5)
    )
    for name, value in (("collision-radius", radius), ("convergence-threshold", threshold)):
        if not value > 0.0:
            raise ConfigError(f"{name} = {value!r}: must be > 0 m")
    divergence = previous.get("divergence")
    if divergence is not None and not (
        isinstance(divergence, dict) and isinstance(divergence.get("time_s"), (int, float))
    ):
        raise ConfigError(f"{previous_path}: divergence = {divergence!r}: must be a mapping with time_s and reason")
    summary = summarize(
        log,
        plant=previous.get("plant", "unknown"),
        collision_radius_m=radius,
        convergence_threshold_m=threshold,
        wall_time_s=_number(previous_path, previous, "wall_time_s", 0.0),
        diverged=bool(previous.get("diverged", False)),
        divergence=divergence,
    )
    if "scenario" in previous or "name" in meta:
        summary = {
            "scenario": previous.get("scenario", meta.get("name")),
            "seed": previous.get("seed", meta.get("seed")),
            **summary,
        }
    out = prepare_output_dir(out_dir if out_dir is not None else folder / "analysis", "--out")
    clear_previous_run(out, ("summary.json", "plots"))
    if plots and len(log):
        from testbed.analysis.plots import make_plots

        limits = meta.get("limits")
        if not isinstance(limits, dict):
            limits = None
        try:
            make_plots(log, out / "plots", title=f"analysis of {path}", collision_radius_m=radius, limits=limits)
        except OSError as exc:
            raise output_error(exc, out / "plots", "write the plots") from None
    files = sorted({*run_files(out, ("summary.json", "plots")), "summary.json"})
    write_json_atomic(out / "summary.json", {**summary, "files": files})
    return summary
