"""`formation report`'s pieces: the separation measures it reports, and a short report end to end."""

import numpy as np
import pandas as pd
import pytest

from testbed.studies.paper_report import closest_approach, deadlock_interval, run_report


def _log(t, positions, errors=None):
    """A log with columns t, uav, x, z (and e_x, e_z) from positions[u] = (T, 2) arrays."""
    rows = []
    for u, p in positions.items():
        e = np.zeros_like(p) if errors is None else errors[u]
        for k, tk in enumerate(t):
            rows.append({"t": tk, "uav": u, "x": p[k, 0], "z": p[k, 1], "e_x": e[k, 0], "e_z": e[k, 1]})
    return pd.DataFrame(rows)


def test_closest_approach_is_the_smallest_local_minimum_of_a_pair_distance():
    t = np.linspace(0.0, 10.0, 101)
    # 1 and 2 pass each other 3 m apart at t = 4 s; 1 and 3 only separate from 1 m at the start
    p1 = np.column_stack([t, np.zeros_like(t)])
    p2 = np.column_stack([8.0 - t, np.full_like(t, 3.0)])
    p3 = np.column_stack([t, -1.0 - t])
    ca = closest_approach(_log(t, {1: p1, 2: p2, 3: p3}))
    assert ca is not None
    d, when, pair = ca
    assert pair == [1, 2] and abs(when - 4.0) < 1e-9 and abs(d - 3.0) < 1e-12  # exact: 3 m at t = 4 s
    assert closest_approach(_log(t, {1: p1, 3: p3})) is None  # opening from the start: no approach


def test_deadlock_interval():
    t = np.linspace(0.0, 10.0, 11)
    e = np.where((t >= 3.0) & (t <= 6.0), 6.5, 12.0 - t)[:, None] * np.array([[1.0, 0.0]])
    log = _log(t, {1: np.zeros((11, 2)), 2: np.ones((11, 2))}, errors={1: e, 2: e})
    assert deadlock_interval(log, 6.55) == (3.0, 6.0)
    assert deadlock_interval(log, 20.0) is None


@pytest.mark.slow
def test_a_short_report_on_the_simplified_plant(tmp_path):
    path = run_report(tmp_path, plants=("simplified",), durations={"paper": 3.0, "saturation": 2.0, "two": 3.0})
    text = path.read_text()
    rows = [ln for ln in text.splitlines() if ln.startswith("| ") and ln[2].isdigit()]
    assert len(rows) == 7 and all(ln.count(" | ") == 3 for ln in rows)  # claim, paper, one plant, holds
    for name in ("claim5_simplified.png", "claim6_simplified.png", "claim7_simplified.png", "figures.json"):
        assert (tmp_path / "reproduction" / name).stat().st_size > 0
