"""The command line's progress bars, both tqdm's on stderr: a flight's (``formation run``, ``formation animate``:
the share done and the flight time reached) and a sweep's (``formation sweep``: runs done and failed, the rate
and the ETA)."""

from __future__ import annotations

import sys
from collections.abc import Callable

__all__ = ["FlightProgress", "sweep_progress"]


class FlightProgress:
    """A bar over a flight: call it with (fraction done 0 .. 1, flight time reached [s]); :meth:`close` ends the
    line.  Also a context manager."""

    def __init__(self) -> None:
        from tqdm import tqdm

        self._bar = tqdm(
            total=1000,
            file=sys.stderr,
            dynamic_ncols=True,
            bar_format="{l_bar}{bar}| {elapsed}<{remaining}{postfix}",
        )

    def __call__(self, fraction: float, t: float) -> None:
        self._bar.n = min(1000, max(0, round(1000 * fraction)))
        self._bar.set_postfix_str(f"t = {t:.1f} s", refresh=False)
        self._bar.refresh()

    def close(self) -> None:
        self._bar.close()

    def __enter__(self) -> FlightProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def sweep_progress() -> Callable[[int, int, int], None] | None:
    """A sweep's bar, called with (runs done, of them failed, runs in all), or None when stderr is not a terminal."""
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    bar: list = []

    def update(done: int, failed: int, total: int) -> None:
        if not bar:
            bar.append(tqdm(total=total, initial=done, unit="run", file=sys.stderr, dynamic_ncols=True))
        b = bar[0]
        b.set_postfix_str(f"failed {failed}", refresh=False)
        b.update(done - b.n)
        if done >= total:
            b.close()

    return update
