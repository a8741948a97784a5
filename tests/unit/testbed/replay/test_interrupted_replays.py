"""Replays stopped by SIGINT or SIGTERM mid-write (docs/errors.md, "Signals"): each ``formation animate`` (GIF, MP4)
and ``formation export`` runs in its own process on the golden paper_diamond log (10 s, simplified plant; the
export on that log repeated to 200 s, so that it writes for seconds), and the signal is sent once its temporary
file beside the output has appeared (the render or the export is under way).

What must hold: the exit code is 128 + the signal, stderr is the one line ``interrupted by SIG...``, no file of the
requested name is left unless one was there before, and then it is byte-identical, the temporary file is gone,
and no ffmpeg outlives the command.  Every wait is bounded (``WAIT_S``).
"""

from __future__ import annotations

import gzip
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from testbed.replay.acmi import ACMI_COLUMNS

ROOT = Path(__file__).resolve().parents[4]
GOLDEN = ROOT / "tests" / "integration" / "data" / "golden" / "paper_diamond_simplified_10s.csv.gz"
WAIT_S = 60.0  # longest wait for the temporary file, for the exit and for the process group to be gone
EARLIER = b"an earlier, finished file of this name\n"

pytestmark = pytest.mark.slow


def start(argv: list[str]) -> subprocess.Popen:
    """``formation *argv`` in a process of its own session (its group holds it and its ffmpeg)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, "-m", "testbed.cli.main", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
        start_new_session=True,
    )


def interrupted(argv: list[str], out: Path, signum: int, whole_group: bool, after_s: float) -> tuple[int, str]:
    """Start ``formation *argv``, wait for the temporary file of ``out`` to appear and ``after_s`` more, send
    ``signum`` (to the whole process group, as a terminal's Ctrl-C does, or to the command alone, as ``kill``
    does); (exit code, stderr)."""
    proc = start(argv)
    try:
        deadline = time.monotonic() + WAIT_S
        while not list(out.parent.glob(f".{out.name}.tmp-*")):
            if proc.poll() is not None:
                err = proc.stderr.read() if proc.stderr else ""
                pytest.fail(f"finished (exit {proc.returncode}) before its temporary file was seen: {err}")
            if time.monotonic() > deadline:
                pytest.fail(f"no temporary file .{out.name}.tmp-* within {WAIT_S:g} s")
            time.sleep(0.01)
        time.sleep(after_s)
        assert proc.poll() is None, "finished before the signal: make the replay longer"
        if whole_group:
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        _, err = proc.communicate(timeout=WAIT_S)
        deadline = time.monotonic() + WAIT_S
        while True:  # the process group (ffmpeg included) is gone
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                break
            assert time.monotonic() < deadline, "a process of the command (ffmpeg?) outlived it"
            time.sleep(0.05)
        return proc.returncode, err
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=WAIT_S)


def check(code: int, err: str, signum: int, out: Path, earlier: bool) -> None:
    assert code == 128 + signum, err
    assert err.strip().splitlines() == [f"formation {'export' if out.suffix == '.acmi' else 'animate'}: "
                                        f"interrupted by {signal.Signals(signum).name}"], err  # fmt: skip
    if earlier:
        assert out.read_bytes() == EARLIER
    else:
        assert not os.path.lexists(out)
    assert not list(out.parent.glob(f".{out.name}.tmp-*"))


@pytest.fixture(scope="module")
def log(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("golden") / "log.csv"
    path.write_bytes(gzip.decompress(GOLDEN.read_bytes()))
    return path


@pytest.mark.parametrize(
    ("suffix", "signum", "whole_group", "earlier"),
    [
        (".gif", signal.SIGINT, True, False),
        (".gif", signal.SIGTERM, False, True),
        (".mp4", signal.SIGINT, True, True),
        (".mp4", signal.SIGTERM, False, False),
    ],
    ids=("gif-SIGINT", "gif-SIGTERM-over-earlier", "mp4-SIGINT-over-earlier", "mp4-SIGTERM"),
)
def test_an_interrupted_render_leaves_no_partial_video(log, tmp_path, suffix, signum, whole_group, earlier):
    out = tmp_path / f"film{suffix}"
    if earlier:
        out.write_bytes(EARLIER)
    # 10 s at 1x: 251 frames, several seconds of rendering on this machine even at 20 dpi
    argv = ["animate", str(log), "--out", str(out), "--speed", "1", "--dpi", "20", "--quiet"]
    code, err = interrupted(argv, out, signum, whole_group, after_s=0.5)  # a few frames into the render
    check(code, err, signum, out, earlier)


@pytest.fixture(scope="module")
def long_log(log, tmp_path_factory) -> Path:
    """The golden log's ACMI columns repeated 100 times one after the other (1,002 s, 50,100 ticks of 4 followers,
    37 MB)."""
    golden = pd.read_csv(log)[list(ACMI_COLUMNS)]
    span = float(golden["t"].max()) + 0.02
    parts = []
    for k in range(100):
        part = golden.copy()
        part["t"] = np.round(part["t"] + k * span, 6)
        parts.append(part)
    path = tmp_path_factory.mktemp("long") / "log.csv"
    pd.concat(parts).to_csv(path, index=False)
    return path


@pytest.mark.parametrize(
    ("signum", "earlier"), [(signal.SIGINT, True), (signal.SIGTERM, False)], ids=("SIGINT-over-earlier", "SIGTERM")
)
def test_an_interrupted_export_leaves_no_partial_recording(long_log, tmp_path, signum, earlier):
    out = tmp_path / "flight.txt.acmi"
    if earlier:
        out.write_bytes(EARLIER)
    # at once: the export takes about a second after its temporary file appears
    code, err = interrupted(["export", str(long_log), "--out", str(out)], out, signum, signum == signal.SIGINT, 0.0)
    check(code, err, signum, out, earlier)
