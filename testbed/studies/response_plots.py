"""The panels of `formation response`: one state per panel, each plant's trace, for the longitudinal and the
lateral steps alike (:mod:`testbed.studies.plant_response`, :mod:`testbed.studies.lateral_response`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["plot_plant_panels"]

PLANT_STYLES = (("jsbsim", "-"), ("simplified", "--"))


def plot_plant_panels(
    log: pd.DataFrame,
    panels: Sequence[tuple[str, str]],
    path: Path | str,
    title: str,
    overlays: Mapping[str, Sequence[tuple[str, str, str]]] | None = None,
    legends: Sequence[str] = (),
) -> None:
    """A 4 x 2 grid of ``panels`` ((column, y label) each) of ``log`` (rows t, plant, the columns), each plant's
    trace in its style; ``overlays``: per panel column, more (column, style, label suffix) traces of each plant (drawn
    where finite); ``legends``: the panels that get a legend (none given: the first); unused axes are left blank."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    overlays = overlays or {}
    fig, axes = plt.subplots(4, 2, figsize=(11, 10), sharex=True)
    for ax, (col, label) in zip(axes.flat, panels):
        for plant, style in PLANT_STYLES:
            part = log[log.plant == plant]
            if not len(part):
                continue
            ax.plot(part.t, part[col], style, label=plant)
            for extra, extra_style, suffix in overlays.get(col, ()):
                if np.isfinite(part[extra]).any():
                    ax.plot(part.t, part[extra], extra_style, label=f"{plant} {suffix}")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if col in legends:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    if not legends:
        axes.flat[0].legend()
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
