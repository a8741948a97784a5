"""Fly one scenario on two plants and compare them tick by tick."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from controller.errors import ConfigError
from fdm_bridge.registry import plant_names
from testbed.files.writing import clear_previous_run, output_error, prepare_output_dir, run_files, write_json_atomic

COMPARED = ("x", "z", "V", "gamma", "alpha", "q", "thrust_n", "elevator_rad", "e_x", "e_z", "l")
"""The columns compared, each where both logs have it; a 3-D flight's logs add :data:`COMPARED_3D` (a 2-D log has
none of them, so a 2-D comparison is what it was)."""
COMPARED_3D = ("y", "chi", "phi", "e_y", "e_slot", "e_cross", "bank_cmd_rad")


def log_differences(a: pd.DataFrame, b: pd.DataFrame, columns=COMPARED + COMPARED_3D) -> dict:
    """Per-column RMS and max |difference| over the (t, uav) rows both logs have."""
    merged = a.merge(b, on=["t", "uav"], suffixes=("_a", "_b"))
    if merged.empty:
        raise ConfigError("compare: the two logs share no (t, uav) rows")
    out = {}
    for col in columns:
        if f"{col}_a" in merged and f"{col}_b" in merged:
            d = merged[f"{col}_a"].to_numpy() - merged[f"{col}_b"].to_numpy()
            out[col] = {"rms": float(np.sqrt(np.mean(d * d))), "max_abs": float(np.max(np.abs(d)))}
    return out


def compare_scenario(scenario, out_dir: Path, duration_s=None, seed=None, plants=("jsbsim", "simplified")) -> dict:
    """Fly ``scenario`` on the two registered ``plants`` (:func:`fdm_bridge.registry.plant_names`; the same one
    twice is allowed) into ``out_dir`` and compare their logs."""
    from testbed.flight.run import run_scenario

    if len(plants) != 2 or any(p not in plant_names() for p in plants):
        raise ConfigError(f"plants = {','.join(plants)!r}: must be two of {', '.join(plant_names())}")
    out_dir = prepare_output_dir(out_dir, "out")
    keys = [p if plants[0] != plants[1] else f"{p}_{i + 1}" for i, p in enumerate(plants)]
    names = ("summary.json", "compare.csv", "plots", *keys)
    clear_previous_run(out_dir, names)
    results = {}
    for key, plant in zip(keys, plants):
        results[key] = run_scenario(
            scenario, plant=plant, duration_s=duration_s, seed=seed, out_dir=out_dir / key, plots=False
        )
        if results[key].interrupted is not None:  # stopped by a signal: no second flight, no comparison
            summary = {"plants": {k: r.summary.as_dict() for k, r in results.items()}, "interrupted": True}
            write_json_atomic(
                out_dir / "summary.json", {**summary, "files": sorted({*run_files(out_dir, names), "summary.json"})}
            )
            return summary
    (ka, ra), (kb, rb) = results.items()
    both = pd.concat([ra.log.assign(plant=ka), rb.log.assign(plant=kb)], ignore_index=True)
    summary = {
        "plants": {k: r.summary.as_dict() for k, r in results.items()},
        "difference": log_differences(ra.log, rb.log),
    }
    try:
        both.to_csv(out_dir / "compare.csv", index=False, float_format="%.12g")
        plot_comparison(both, out_dir / "plots")
    except OSError as exc:
        raise output_error(exc, out_dir, "write the comparison") from None
    files = sorted({*run_files(out_dir, names), "summary.json"})
    write_json_atomic(out_dir / "summary.json", {**summary, "files": files})
    return summary


def plot_comparison(both: pd.DataFrame, out_dir: Path) -> list[Path]:
    """Overlays of the two plants: trajectories, states and inputs, one colour per follower."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    plants = list(dict.fromkeys(both.plant))
    styles = dict(zip(plants, ("-", "--")))
    paths = []
    fig, ax = plt.subplots(figsize=(10, 5))
    for (plant, uav), g in both.groupby(["plant", "uav"]):
        ax.plot(g.x, g.z, styles[plant], color=f"C{int(uav) - 1}", label=f"UAV{int(uav)} {plant}")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    paths.append(out_dir / "trajectories.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    panels = (
        ("V", "V [m/s]"),
        ("gamma", "gamma [rad]"),
        ("alpha", "alpha [rad]"),
        ("q", "q [rad/s]"),
        ("e_x", "e_x [m]"),
        ("e_z", "e_z [m]"),
        ("thrust_n", "thrust [N]"),
        ("elevator_rad", "elevator [rad]"),
    )
    fig, axes = plt.subplots(4, 2, figsize=(12, 11), sharex=True)
    for ax, (col, label) in zip(axes.flat, panels):
        for (plant, uav), g in both.groupby(["plant", "uav"]):
            ax.plot(g.t, g[col], styles[plant], color=f"C{int(uav) - 1}", lw=1)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(" (solid) vs ".join(plants) + " (dashed)")
    fig.tight_layout()
    paths.append(out_dir / "states.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
