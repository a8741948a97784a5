"""SIGINT and SIGTERM as one kind of interruption that the closed loop ends cleanly (docs/errors.md).

Python turns SIGINT into :class:`KeyboardInterrupt`; :func:`stop_on_signals` makes SIGTERM raise
:class:`Interrupted`, a ``KeyboardInterrupt`` that remembers its signal, so the closed loop's one handler
stops the flight at a tick boundary, the log is flushed and the summary says ``interrupted: true``.  The
command line then exits ``128 + signal`` (130 for SIGINT, 143 for SIGTERM), the shell's convention.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator

__all__ = ["Interrupted", "signal_of", "stop_on_signals", "exit_code"]


class Interrupted(KeyboardInterrupt):
    """A stop asked for by a signal other than SIGINT (``signum``)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def signal_of(exc: BaseException) -> int:
    """The signal behind an interruption: ``exc.signum`` for :class:`Interrupted`, else SIGINT."""
    return int(getattr(exc, "signum", signal.SIGINT))


def exit_code(signum: int) -> int:
    """128 + the signal's number: 130 for SIGINT, 143 for SIGTERM."""
    return 128 + int(signum)


def _raise(signum: int, frame: object) -> None:
    raise Interrupted(signum)


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block SIGTERM raises :class:`Interrupted` (SIGINT keeps Python's KeyboardInterrupt);
    the previous handler is restored after.  A no-op outside the main thread."""
    try:
        previous = signal.signal(signal.SIGTERM, _raise)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
