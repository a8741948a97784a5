"""A flight in a hostile environment, as a separate ``formation run`` process (docs/errors.md):

* stopped by SIGINT or SIGTERM mid-flight: the flight ends at a tick boundary, the log holds whole rows up to
  there, summary.json says ``interrupted: true`` with the signal, and the exit code is 130 / 143;
* on a file system that fills up (a 200 kB file size limit, RLIMIT_FSIZE, which fails a write exactly as a
  full disk does, with EFBIG instead of ENOSPC): the log keeps every whole row that fitted, the summary says
  why the flight stopped, and the command ends with one line and exit 3.
"""

from __future__ import annotations

import json
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from testbed.files import log_csv as logs

ROOT = Path(__file__).resolve().parents[2]
FORMATION = Path(sys.executable).parent / "formation"
PAPER = ROOT / "scenarios" / "paper_diamond.yaml"


def whole_rows(path: Path) -> int:
    text = path.read_text()
    assert text.endswith("\n")
    lines = text.splitlines()
    assert lines[0].split(",") == list(logs.COLUMNS)
    assert all(len(line.split(",")) == len(logs.COLUMNS) for line in lines)
    return len(lines) - 1


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_mid_flight_ends_it_cleanly(tmp_path, sig):
    out = tmp_path / "run"
    # an hour of flight on the simplified plant: seconds of work, so the signal lands mid-flight
    argv = [FORMATION, "run", PAPER, "--plant", "simplified", "--duration", "3600", "--no-plots", "--out", out]
    proc = subprocess.Popen([str(a) for a in argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = out / "log.csv"
    deadline = time.monotonic() + 240.0  # the first run in a fresh environment compiles the kernels first
    while not (log.exists() and log.stat().st_size > 100_000) and time.monotonic() < deadline:
        time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, err
    assert f"interrupted by {sig.name}" in err.strip().splitlines()[-1] and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["signal"] == sig.name
    assert 0.0 < summary["duration_s"] < 3600.0
    rows = whole_rows(log)
    assert rows > 0 and summary["files"] == ["log.csv", "scenario.resolved.yaml", "summary.json"]


def _limit_file_size() -> None:
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
    resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))


@pytest.mark.slow
def test_a_full_file_system_leaves_whole_rows_and_an_honest_summary(tmp_path):
    out = tmp_path / "run"
    argv = [FORMATION, "run", PAPER, "--plant", "simplified", "--out", out]  # plots on: they are skipped
    done = subprocess.run(
        [str(a) for a in argv], capture_output=True, text=True, timeout=300, preexec_fn=_limit_file_size
    )
    assert done.returncode == 3, done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith("formation run: error: ") and "log.csv" in line and "File too large" in line
    assert "Traceback" not in done.stderr
    rows = whole_rows(out / "log.csv")
    assert (out / "log.csv").stat().st_size > 150_000 and rows > 0  # filled up to the limit with whole rows
    summary = json.loads((out / "summary.json").read_text())
    assert "File too large" in summary["log_error"] and summary["duration_s"] < 60.0
    assert summary["files"] == ["log.csv", "scenario.resolved.yaml", "summary.json"]  # no plots of a cut log
