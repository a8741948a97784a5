"""The address of a dask scheduler for ``formation sweep`` (``--scheduler``, else ``DASK_SCHEDULER_ADDRESS``),
checked before anything is written or flown (docs/errors.md).

* Its form at once: ``[tcp|tls|ws|wss]://host:port`` or ``host:port``, the host a name, an IPv4 address or a
  bracketed IPv6 address, the port 1 .. 65535.  Anything else is one line naming the option or the variable.
* That something answers there (:func:`probe`): a TCP connection within :data:`PROBE_S`.  Nothing listening
  (refused), no route, a name that does not resolve or no answer in time is one line too.  Both are exit 2:
  the address is the user's to correct, as a file named on the command line that is missing.

Light on purpose (the standard library only): the command line checks the address before it imports dask.
"""

from __future__ import annotations

import os
import re
import socket
from dataclasses import dataclass

from controller.errors import ConfigError

__all__ = ["SchedulerAddress", "scheduler_address", "probe", "PROBE_S", "ENV"]

ENV = "DASK_SCHEDULER_ADDRESS"
PROBE_S = 3.0
"""How long :func:`probe` waits for a TCP connection [s]; a scheduler on a working network answers in milliseconds."""
CONNECT_S = 10.0
"""How long the dask client then waits for the scheduler's handshake [s] (dask's own default is 30 s)."""
SCHEMES = ("tcp", "tls", "ws", "wss")
_FORM = re.compile(
    r"(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?)"
    r":(?P<port>[0-9]+)"
)
_ALLOWED = "[tcp|tls|ws|wss]://HOST:PORT with PORT in 1 .. 65535 (e.g. tcp://10.0.0.5:8786)"


@dataclass(frozen=True)
class SchedulerAddress:
    """A checked address: ``text`` as given, where it came from (``--scheduler`` or the variable), its parts."""

    text: str
    what: str
    scheme: str
    host: str
    port: int


def scheduler_address(option: str | None) -> SchedulerAddress | None:
    """The scheduler to use: ``option`` (``--scheduler``), else :data:`ENV` if set and not empty, else None (a
    local cluster).  Raises a one-line :class:`ConfigError` naming the option or the variable when its form is
    not an address."""
    if option is not None:
        text, what = option, "--scheduler"
    else:
        text, what = os.environ.get(ENV, ""), ENV
        if not text.strip():
            return None
    m = _FORM.fullmatch(text.strip())
    if m is None:
        raise ConfigError(f"{what} = {text!r}: must be a dask scheduler address {_ALLOWED}")
    scheme = (m.group("scheme") or "tcp").lower()
    if scheme not in SCHEMES:
        raise ConfigError(f"{what} = {text!r}: the scheme {scheme!r} is not one of {', '.join(SCHEMES)}")
    port = int(m.group("port")) if len(m.group("port")) <= 5 else 0
    if not 1 <= port <= 65535:
        raise ConfigError(f"{what} = {text!r}: the port must be in 1 .. 65535")
    return SchedulerAddress(text.strip(), what, scheme, m.group("host").strip("[]"), port)


def probe(address: SchedulerAddress, timeout_s: float = PROBE_S) -> None:
    """Raise a one-line :class:`ConfigError` unless a TCP connection to ``address`` opens within ``timeout_s``."""
    try:
        with socket.create_connection((address.host, address.port), timeout=timeout_s):
            pass
    except TimeoutError:
        raise ConfigError(
            f"{address.what} = {address.text!r}: no dask scheduler answers there (no answer in {timeout_s:g} s)"
        ) from None
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise ConfigError(f"{address.what} = {address.text!r}: no dask scheduler answers there ({reason})") from None
