"""The one place that sets numba up for the controller's kernels.

Every per-follower equation of the law is a plain Python function decorated with :func:`jit`.
Compiled, it is the fast path; with the environment variable ``NUMBA_DISABLE_JIT=1`` numba hands
back the undecorated function and the same source runs as ordinary Python: the readable
reference, used by the test lane that runs the controller's unit tests with the JIT off.

Options, once for all kernels:

* ``cache=True``: compiled code is kept beside the source (``__pycache__``), so only the first run
  in a fresh environment compiles.
* ``error_model="numpy"``: a float division by zero gives inf or NaN, as numpy does, instead of
  raising ``ZeroDivisionError`` inside the loop (the flight envelope check then stops the run).
* no ``fastmath``: IEEE semantics, so NaN tests and signed zeros behave as written.

Kernels take scalars, parameter records (NamedTuples built by each parameter dataclass's
``record()``) and, where a follower reads its neighbours, arrays; they never allocate per tick.
"""

from __future__ import annotations

from typing import Callable, TypeVar

import numba

__all__ = ["jit", "JIT_ENABLED"]

F = TypeVar("F", bound=Callable[..., object])

JIT_ENABLED: bool = not numba.config.DISABLE_JIT
"""False when ``NUMBA_DISABLE_JIT=1``: every kernel is then plain Python."""

_njit = numba.njit(cache=True, error_model="numpy")


def jit(function: F) -> F:
    """Compile ``function`` with the project's numba options (module docstring)."""
    return _njit(function)  # type: ignore[no-any-return]


def compiled_entry(kernel: Callable[..., object], *example_args: object) -> Callable[..., object]:
    """The compiled function of ``kernel`` for the types of ``example_args``, without the dispatcher.

    numba's dispatcher types every argument on every call; for the nested parameter records that
    costs far more than the kernel itself (about 180 us against 11 us for the controller's tick on
    four followers).  A loop that calls a kernel from Python many times with arguments of the same
    types calls this entry instead: it compiles (or loads from the cache) once and then only
    converts the arguments (about 7 us).  The caller must pass arguments of exactly those types.
    With the JIT disabled it is ``kernel`` itself.
    """
    if not JIT_ENABLED:
        return kernel
    dispatcher: numba.core.registry.CPUDispatcher = kernel  # type: ignore[assignment]
    signature = tuple(dispatcher.typeof_pyval(a) for a in example_args)
    dispatcher.compile(signature)
    return dispatcher.overloads[signature].entry_point  # type: ignore[no-any-return]
