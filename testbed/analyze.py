"""Recompute a run's summary and plots from its log.csv alone (also a log of an earlier version,
as long as it has the columns the metrics need, docs/log-format.md)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import yaml

from controller.errors import ConfigError
from testbed.logs import read_csv_log

REQUIRED = ("t", "uav", "x", "z", "e_x", "e_z", "b_x", "b_z", "c", "l", "l_bound", "thrust_cmd_n", "elevator_cmd_rad")


def read_log(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise ConfigError(f"log = {str(path)!r}: no such file")
    try:
        log = read_csv_log(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ConfigError(f"log = {str(path)!r}: not a CSV file ({type(exc).__name__})") from None
    missing = [c for c in REQUIRED if c not in log.columns]
    if missing:
        raise ConfigError(f"log = {str(path)!r}: missing columns {', '.join(missing)} (see docs/log-format.md)")
    return log


def analyze_log(
    path: Path,
    out_dir: Path | None = None,
    *,
    plots: bool = True,
    collision_radius_m: float | None = None,
    convergence_threshold_m: float | None = None,
) -> dict:
    """Summary of ``path`` (written to ``out_dir/summary.json``, default ``<log folder>/analysis``)."""
    from testbed.metrics import summarize

    log = read_log(path)
    folder = path.parent
    resolved = folder / "scenario.resolved.yaml"
    meta = yaml.safe_load(resolved.read_text()) if resolved.is_file() else {}
    previous = folder / "summary.json"
    previous = json.loads(previous.read_text()) if previous.is_file() else {}
    radius = collision_radius_m if collision_radius_m is not None else float(meta.get("collision_radius_m", 1.0))
    threshold = (
        convergence_threshold_m
        if convergence_threshold_m is not None
        else float(meta.get("convergence_threshold_m", 0.5))
    )
    summary = summarize(
        log,
        plant=previous.get("plant", "unknown"),
        collision_radius_m=radius,
        convergence_threshold_m=threshold,
        wall_time_s=float(previous.get("wall_time_s", 0.0)),
        diverged=bool(previous.get("diverged", False)),
        divergence=previous.get("divergence"),
    )
    if "scenario" in previous or "name" in meta:
        summary = {
            "scenario": previous.get("scenario", meta.get("name")),
            "seed": previous.get("seed", meta.get("seed")),
            **summary,
        }
    out = out_dir if out_dir is not None else folder / "analysis"
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if plots and len(log):
        from testbed.plots import make_plots

        limits = meta.get("limits")
        make_plots(log, out / "plots", title=f"analysis of {path}", collision_radius_m=radius, limits=limits)
    return summary
