"""A sweep's report: ``report.md`` with PNG figures from its results table (docs/campaigns.md).

* Per grid cell: the runs by status, how many were *safe* and how many *converged*, each as a rate with its
  Wilson 95 % interval (``scipy.stats.binomtest(...).proportion_ci(method="wilson")``), and the median of
  each reported metric.
* ``figures/<metric>.png``: each metric's distribution per cell (every run a point, over a box of the
  quartiles).  The metrics are the minimum separation and the convergence time, then the sweep's
  ``metrics`` (any numeric column of the results table, e.g. ``conditions.shape_error_rms_m``).
* For each grid axis of text values (a categorical field such as ``controller.position_law``, or ``plant``):
  its values side by side in every combination of the other axes (a table and ``figures/compare_<axis>.png``),
  and the paired differences of each metric over the runs of the same seed, which share their draws and
  their disturbances' realisations.

A run is *safe* when it flew to the end (status ``ok``) and no pair came closer than the collision radius
(``min_separation_m >= collision_radius_m``); it *converged* when its summary has a convergence time (every
follower within ``convergence_threshold_m`` of its slot from then on).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from testbed.campaigns.sweep_file import Sweep, column_value
from testbed.files.writing import output_error, write_text_atomic

__all__ = ["Rate", "wilson", "write_report", "BASE_METRICS"]

_DPI = 110
_CONFIDENCE = 0.95
BASE_METRICS = ("min_separation_m", "convergence_time_s")
"""The metrics every report shows; a sweep's ``metrics`` come after them."""


@dataclass(frozen=True)
class Rate:
    """k successes of n with the Wilson interval at 95 %."""

    k: int
    n: int
    low: float
    high: float

    @property
    def value(self) -> float:
        return self.k / self.n if self.n else math.nan

    def text(self) -> str:
        if not self.n:
            return "-"
        return f"{self.k}/{self.n} = {self.value:.2f} [{self.low:.2f}, {self.high:.2f}]"


def wilson(k: int, n: int) -> Rate:
    """``k`` of ``n`` with its Wilson score interval (scipy)."""
    if n == 0:
        return Rate(0, 0, math.nan, math.nan)
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=_CONFIDENCE, method="wilson")
    return Rate(int(k), int(n), float(ci.low), float(ci.high))


def is_safe(row: dict) -> bool:
    sep, radius = row.get("min_separation_m"), row.get("collision_radius_m")
    return row.get("status") == "ok" and sep is not None and radius is not None and sep >= radius


def has_converged(row: dict) -> bool:
    return row.get("status") == "ok" and row.get("convergence_time_s") is not None


def _values(rows: Sequence[dict], metric: str) -> np.ndarray:
    """The finite numbers of ``metric`` in ``rows`` (a run without it, or with null, has none)."""
    out = []
    for r in rows:
        v = r.get(metric)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
            out.append(float(v))
    return np.array(out)


def _median(rows: Sequence[dict], metric: str) -> str:
    a = _values(rows, metric)
    return f"{np.median(a):.3g}" if a.size else "-"


def _table(header: Sequence[str], body: list[list[str]]) -> list[str]:
    clean = [[str(c).replace("|", "\\|") for c in row] for row in [list(header), *body]]
    return [
        "| " + " | ".join(clean[0]) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(r) + " |" for r in clean[1:]),
    ]


def _save(fig: Figure, path: Path) -> None:
    try:
        fig.savefig(path, dpi=_DPI)
    except OSError as exc:
        raise output_error(exc, path, "write") from None


def _file_name(path: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in path).strip("_")


def _boxes(
    ax, groups: list[np.ndarray], positions: Sequence[float] | np.ndarray, width: float, color: str = "tab:blue"
) -> None:
    """Each group's runs as points over a box of its quartiles (empty groups are skipped)."""
    shown = [(p, d) for p, d in zip(positions, groups) if d.size]
    if not shown:
        return
    ax.boxplot([d for _, d in shown], positions=[p for p, _ in shown], widths=width, showfliers=False)
    jitter = np.random.default_rng(0)  # the points' horizontal spread only
    for p, d in shown:
        ax.plot(p + jitter.uniform(-width / 3, width / 3, d.size), d, ".", alpha=0.5, color=color)


def _distribution(cells: list[tuple[int, list[dict]]], metric: str, path: Path, radius: float | None) -> None:
    fig = Figure(figsize=(max(6.0, 0.9 * len(cells) + 2.0), 4.2), layout="constrained")
    ax = fig.subplots()
    positions = np.arange(1, len(cells) + 1)
    _boxes(ax, [_values(rows, metric) for _, rows in cells], positions, 0.5)
    if metric == "min_separation_m" and radius is not None:
        ax.axhline(radius, color="tab:red", lw=1, ls="--", label="collision radius")
        ax.legend(loc="best")
    ax.set_xticks(positions, [str(c + 1) for c, _ in cells])
    ax.set_xlabel("grid cell (table in report.md)")
    ax.set_ylabel(metric)
    _save(fig, path)


def _comparison(sweep: Sweep, rows: list[dict], axis_index: int, metrics: Sequence[str], folder: Path) -> list[str]:
    """The values of the categorical axis ``axis_index`` side by side (markdown lines; writes its figure)."""
    axis = sweep.axes[axis_index]
    name = axis.path.text
    others = [a.path.text for k, a in enumerate(sweep.axes) if k != axis_index]
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(o) for o in others), []).append(r)
    body = []
    for key, group in groups.items():
        for value in axis.values:
            sel = [r for r in group if r.get(name) == value]
            body.append(
                [
                    *(str(k) for k in key),
                    str(value),
                    str(len(sel)),
                    wilson(sum(map(is_safe, sel)), len(sel)).text(),
                    wilson(sum(map(has_converged, sel)), len(sel)).text(),
                    *(_median(sel, m) for m in metrics),
                ]
            )
    header = [*others, name, "runs", "safe", "converged", *(f"median {m}" for m in metrics)]
    lines = [f"### {name}", "", *_table(header, body), ""]
    fig = Figure(
        figsize=(max(6.0, 1.2 * len(groups) * len(axis.values) + 2.0), 3.2 * len(metrics)), layout="constrained"
    )
    axes = fig.subplots(len(metrics), 1, squeeze=False)[:, 0]
    width = 0.8 / len(axis.values)
    for ax, metric in zip(axes, metrics):
        for v, value in enumerate(axis.values):
            data = [_values([r for r in group if r.get(name) == value], metric) for group in groups.values()]
            positions = [g + (v - (len(axis.values) - 1) / 2) * width for g in range(len(groups))]
            _boxes(ax, data, positions, width * 0.8, color=f"C{v}")
            ax.plot([], [], "s", color=f"C{v}", label=str(value))
        ax.set_ylabel(metric)
        ax.set_xticks(range(len(groups)), [", ".join(str(k) for k in key) or "all runs" for key in groups])
    axes[0].legend(title=name, loc="best")
    axes[-1].set_xlabel(", ".join(others))
    figure = f"compare_{_file_name(name)}.png"
    _save(fig, folder / "figures" / figure)
    lines += [f"![{name} side by side](figures/{figure})", ""]
    return lines + _paired(others, name, axis.values, metrics, rows)


def _paired(others: list[str], name: str, values: Sequence[Any], metrics: Sequence[str], rows: list[dict]) -> list[str]:
    """Each metric of each value minus that of the first value, over the runs of the same seed and other axes."""
    if len(values) < 2:
        return []
    ref = values[0]
    index = {(tuple(r.get(o) for o in others), r.get(name), r["seed"]): r for r in rows}
    body = []
    for key in dict.fromkeys(k[0] for k in index):
        for value in values[1:]:
            for metric in metrics:
                d = []
                for (k, v, seed), r in index.items():
                    if k == key and v == value and (k, ref, seed) in index:
                        a, b = _values([r], metric), _values([index[(k, ref, seed)]], metric)
                        if a.size and b.size:
                            d.append(a[0] - b[0])
                if d:
                    body.append(
                        [
                            *(str(x) for x in key),
                            str(value),
                            metric,
                            str(len(d)),
                            f"{np.median(d):+.3g}",
                            f"{np.mean(d):+.3g}",
                        ]
                    )
    if not body:
        return []
    header = [*others, name, "metric", "pairs", "median difference", "mean difference"]
    return [
        f"Paired by seed (the same draws and realisations): each value minus `{ref}`.",
        "",
        *_table(header, body),
        "",
    ]


def write_report(sweep: Sweep, rows: list[dict], folder: Path, wall_s: float, where: str, duplicates: int = 0) -> Path:
    """``folder/report.md`` and ``folder/figures/`` from ``rows`` (the results table's rows, in run order);
    ``duplicates``: how many runs were left out as the same scenario as an earlier run."""
    figures = folder / "figures"
    try:
        figures.mkdir(exist_ok=True)
    except OSError as exc:
        raise output_error(exc, figures, "create") from None
    spec = sweep.spec
    metrics = tuple(dict.fromkeys((*BASE_METRICS, *spec.metrics)))
    by_cell: dict[int, list[dict]] = {}
    for r in rows:  # only the cells that have rows (a grid is never enumerated whole)
        by_cell.setdefault(r["cell"], []).append(r)
    cells = sorted(by_cell.items())
    radius = next((r["collision_radius_m"] for r in rows if r.get("collision_radius_m") is not None), None)
    statuses = sorted({r["status"] for r in rows})
    lines = [
        f"# Sweep {spec.name}",
        "",
        *([spec.description.strip(), ""] if spec.description.strip() else []),
        f"Base scenario `{spec.base}`, plant {spec.plant}; {sweep.n_cells} grid cell(s) x {spec.seeds} seed(s) "
        f"({spec.first_seed} .. {spec.first_seed + spec.seeds - 1}) = {sweep.n_runs} runs, {len(rows)} in this "
        f"table.  The last call flew its runs in {wall_s:.0f} s with {where}.",
        *(
            [
                "",
                f"{duplicates} run(s) resolved to the same scenario as an earlier run (the same run key): each is "
                "flown once and is one row, the earlier run's.",
            ]
            if duplicates
            else []
        ),
        "",
        "A run is *safe* when it flew to the end and no pair came closer than the collision radius; it has "
        "*converged* when every follower stayed within the convergence threshold of its slot from some time on. "
        "Rates with their Wilson 95 % intervals.",
        "",
    ]
    body = [
        [
            str(c + 1),
            *(str(column_value(a, v)) for a, v in zip(sweep.axes, sweep.cell(c))),
            str(len(cell_rows)),
            *(str(sum(r["status"] == s for r in cell_rows)) for s in statuses),
            wilson(sum(map(is_safe, cell_rows)), len(cell_rows)).text(),
            wilson(sum(map(has_converged, cell_rows)), len(cell_rows)).text(),
            *(_median(cell_rows, m) for m in metrics),
        ]
        for c, cell_rows in cells
    ]
    header = [
        "cell",
        *(a.path.text for a in sweep.axes),
        "runs",
        *statuses,
        "safe",
        "converged",
        *(f"median {m}" for m in metrics),
    ]
    lines += [*_table(header, body), ""]
    for metric in metrics:
        if not _values(rows, metric).size:
            lines += [f"No run has a number for `{metric}`.", ""]
            continue
        figure = f"{_file_name(metric)}.png"
        _distribution(cells, metric, figures / figure, radius)
        lines += [f"![{metric} per cell](figures/{figure})", ""]
    categorical = [
        k for k, a in enumerate(sweep.axes) if len(a.values) > 1 and all(isinstance(v, str) for v in a.values)
    ]
    if categorical:
        lines += ["## Side by side", ""]
        for k in categorical:
            lines += _comparison(sweep, rows, k, metrics, folder)
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        shown = [
            [str(r["run"]), str(r["cell"] + 1), str(r["seed"]), r["status"], str(r.get("reason", ""))]
            for r in failed[:50]
        ]
        if len(failed) > 50:
            shown.append(["...", "", "", "", f"{len(failed) - 50} more in results.csv"])
        lines += [
            "## Runs that did not fly to the end",
            "",
            *_table(["run", "cell", "seed", "status", "reason"], shown),
            "",
        ]
    path = folder / "report.md"
    write_text_atomic(path, "\n".join(lines) + "\n")
    return path
