"""testbed.flight.run: what a run leaves on disk when a signal arrives after the flight, while it writes."""

from __future__ import annotations

import json
import signal
from pathlib import Path

import pytest

from testbed.flight.interrupts import Interrupted
from testbed.flight.result import FlightResult
from testbed.flight.run import fly

ROOT = Path(__file__).resolve().parents[4]


def test_sigterm_while_the_plots_are_drawn_still_leaves_the_summary(monkeypatch, tmp_path):
    def stopped(self, out_dir):
        raise Interrupted(signal.SIGTERM)

    monkeypatch.setattr(FlightResult, "plot", stopped)
    with pytest.raises(KeyboardInterrupt) as caught:
        fly(ROOT / "scenarios" / "paper_diamond.yaml", "simplified", duration_s=1.0, out_dir=tmp_path, plots=True)
    assert getattr(caught.value, "signum", None) == signal.SIGTERM
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["signal"] == "SIGTERM"
    assert "outputs_interrupted" in summary and "log.csv" in summary["files"]
    assert summary["duration_s"] == pytest.approx(1.0)  # the whole flight is in the log and its summary
