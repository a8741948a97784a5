"""The dask scheduler's address (testbed/campaigns/scheduler.py): its form checked at once, an address where
nothing answers refused after a short wait; each one line, exit 2, naming --scheduler or DASK_SCHEDULER_ADDRESS.

Only loopback addresses: a port that was just bound and closed (nothing listens on it), and a listening socket
of the test's own that never speaks dask."""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import pytest

from testbed.campaigns.scheduler import ENV, scheduler_address
from testbed.cli.main import EXIT_BAD_INPUT, main

ROOT = Path(__file__).resolve().parents[4]
PAPER = (ROOT / "scenarios" / "paper_diamond.yaml").as_posix()


@pytest.fixture
def sweep(tmp_path) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(f"name: t\nbase: {PAPER}\nplant: simplified\nset: {{duration_s: 1.0}}\n")
    return path


def closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("localhost", "must be a dask scheduler address"),
        ("tcp://", "must be a dask scheduler address"),
        ("tcp://127.0.0.1", "must be a dask scheduler address"),
        ("tcp://127.0.0.1:port", "must be a dask scheduler address"),
        ("tcp://127.0.0.1:8786/x", "must be a dask scheduler address"),
        ("tcp://a b:8786", "must be a dask scheduler address"),
        ("http://127.0.0.1:8786", "the scheme 'http' is not one of tcp, tls, ws, wss"),
        ("tcp://127.0.0.1:0", "the port must be in 1 .. 65535"),
        ("tcp://127.0.0.1:65536", "the port must be in 1 .. 65535"),
        ("127.0.0.1:99999999999999999999", "the port must be in 1 .. 65535"),
        ("tcp://[::1:8786", "must be a dask scheduler address"),
    ],
)
@pytest.mark.parametrize("via", ["option", "environment"])
def test_malformed_addresses_are_refused_at_once(sweep, tmp_path, capsys, monkeypatch, address, message, via):
    """Before the sweep is read, for a dry run too: nothing is created."""
    argv = ["sweep", str(sweep), "--out", str(tmp_path / "out"), "--dry-run"]
    if via == "option":
        argv += ["--scheduler", address]
        monkeypatch.delenv(ENV, raising=False)
    else:
        monkeypatch.setenv(ENV, address)
    t = time.perf_counter()
    code = main(argv)
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT and time.perf_counter() - t < 2.0
    assert err.count("\n") == 1 and "Traceback" not in err and message in err
    assert f"{'--scheduler' if via == 'option' else ENV} = {address!r}" in err
    assert not (tmp_path / "out").exists()


def test_good_forms_parse():
    assert scheduler_address("tcp://127.0.0.1:8786").port == 8786
    assert scheduler_address("127.0.0.1:1").scheme == "tcp"
    assert scheduler_address("tls://[::1]:65535").host == "::1"
    assert scheduler_address("ws://scheduler-0.cluster.local:8786").host == "scheduler-0.cluster.local"


@pytest.mark.parametrize("via", ["option", "environment"])
def test_an_address_nothing_listens_on_is_one_line(sweep, tmp_path, capsys, monkeypatch, via):
    """127.0.0.1 on a closed port: refused at once by the probe (the connection is refused), before the output
    folder is created; not after dask's 20 s and not with a traceback."""
    address = f"tcp://127.0.0.1:{closed_port()}"
    argv = ["sweep", str(sweep), "--out", str(tmp_path / "out")]
    if via == "option":
        argv += ["--scheduler", address]
    else:
        monkeypatch.setenv(ENV, address)
    t = time.perf_counter()
    code = main(argv)
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT and time.perf_counter() - t < 5.0
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "no dask scheduler answers there (Connection refused)" in err
    assert not (tmp_path / "out").exists()


def test_a_listener_that_is_no_scheduler_is_one_line(sweep, tmp_path, capsys, monkeypatch):
    """A socket that accepts and never answers: the probe passes, dask's handshake times out (CONNECT_S, shortened
    to 2 s here), one line, exit 2, within 2 s plus dask's own retry pause (bounded at 20 s)."""
    from testbed.campaigns import dask_runs

    monkeypatch.setattr(dask_runs, "CONNECT_S", 2.0)
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    accepted: list[socket.socket] = []
    stop = threading.Event()

    def accept():
        server.settimeout(0.1)
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except OSError:
                pass

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    try:
        address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
        t = time.perf_counter()
        code = main(["sweep", str(sweep), "--out", str(tmp_path / "out"), "--scheduler", address])
        elapsed = time.perf_counter() - t
    finally:
        stop.set()
        thread.join(timeout=5)
        for c in accepted:
            c.close()
        server.close()
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT and elapsed < 20.0, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"--scheduler = {address!r}: no dask scheduler answered there within 2 s" in err
