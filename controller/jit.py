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

import typing
import warnings
from collections.abc import Callable
from typing import TypeVar

import numba
import numpy as np
from numba import types
from numba.extending import overload

__all__ = ["jit", "jit_inline", "jit_uncached", "JIT_ENABLED", "compiled_entry", "record_array", "optional_field"]

F = TypeVar("F", bound=Callable[..., object])

JIT_ENABLED: bool = not numba.config.DISABLE_JIT  # type: ignore[attr-defined]  # set at import from the environment
"""False when ``NUMBA_DISABLE_JIT=1``: every kernel is then plain Python."""

# A 3-D flight's state record extends the 2-D one (fdm_bridge.plant.STATE_3D_FIELDS: the 2-D fields first), which
# numba's typing takes for a subtype: when it types a call with the 3-D record it weighs the kernels compiled for the
# 2-D record too and warns, although it compiles the exact 3-D signature and picks it (an exact match ranks first).
# Calls from Python that could pick the 2-D kernel go through compiled_entry (the exact signature) instead.
warnings.filterwarnings(
    "ignore", message=".*has been considered a subtype of", category=numba.core.errors.NumbaExperimentalFeatureWarning
)

_njit = numba.njit(cache=True, error_model="numpy")
_njit_inline = numba.njit(cache=True, error_model="numpy", inline="always")


def jit_uncached(function: F) -> F:
    """:func:`jit` without the on-disk cache, for a kernel that takes other kernels as arguments.

    numba cannot reload such a kernel from its cache in a later process ("underlying object has
    vanished"): the dispatchers it was typed on are other objects there.  The project's kernels
    call each other directly and are cached; only tests pass kernels around."""
    return numba.njit(error_model="numpy")(function)  # type: ignore[return-value]  # a Dispatcher calls like the function


def jit(function: F) -> F:
    """Compile ``function`` with the project's numba options (module docstring)."""
    return _njit(function)  # type: ignore[return-value]  # a Dispatcher calls like the function it wraps


def jit_inline(function: F) -> F:
    """:func:`jit`, and the function's body is inlined into every compiled caller (numba's ``inline="always"``).

    For the parts of one per-tick kernel that are split out to be read one equation group at a time (the
    controller's inner loops): numba compiles and links each jitted function on its own, so a call between two of
    them is a real call that LLVM cannot inline (docs/performance.md gives what the split inner loops cost
    without it)."""
    return _njit_inline(function)  # type: ignore[return-value]  # a Dispatcher calls like the function it wraps


def compiled_entry(kernel: Callable[..., object], *example_args: object) -> Callable[..., object]:
    """The compiled function of ``kernel`` for the types of ``example_args``, without the dispatcher.

    numba's dispatcher types every argument on every call; for the nested parameter records that
    costs far more than the kernel itself.  A loop that calls a kernel from Python many times with
    arguments of the same types calls this entry instead: it compiles (or loads from the cache) once
    and then only converts the arguments.  The caller must pass arguments of exactly those types.
    With the JIT disabled it is ``kernel`` itself.
    """
    if not JIT_ENABLED:
        return kernel
    dispatcher: numba.core.registry.CPUDispatcher = kernel  # type: ignore[assignment]
    signature = tuple(dispatcher.typeof_pyval(a) for a in example_args)
    dispatcher.compile(signature)
    return dispatcher.overloads[signature].entry_point  # type: ignore[attr-defined]  # numba sets it at compile time


def _dtype_of(record_type: type) -> np.dtype:
    """The numpy dtype mirroring a NamedTuple type of floats, ints, bools and nested NamedTuples."""
    fields: list[tuple[str, typing.Any]] = []
    for name, hint in typing.get_type_hints(record_type).items():
        if hint is float:
            fields.append((name, np.float64))
        elif hint is bool:
            fields.append((name, np.bool_))
        elif hint is int:
            fields.append((name, np.int64))
        elif isinstance(hint, type) and issubclass(hint, tuple) and hasattr(hint, "_fields"):
            fields.append((name, _dtype_of(hint)))
        else:
            raise TypeError(f"{record_type.__name__}.{name}: {hint!r} cannot be a field of a structured record")
    return np.dtype(fields)


def record_array(record: tuple) -> np.ndarray:
    """``record`` (a NamedTuple of scalars and nested NamedTuples) as a (1,) record array with the
    same nested field names: kernels read ``array[0].field.subfield`` exactly as they read the
    NamedTuple's attributes.

    Why: numba converts a nested NamedTuple leaf by leaf on every call from Python (the controller
    has about 200 parameters), a record array in one step.  A loop that crosses
    from Python into compiled code every tick (JSBSim's) passes its constants this way.  The dtype
    depends only on the NamedTuple's type, so compiled code is cached once for all flights.
    """
    dtype = _dtype_of(type(record))
    return np.array([record], dtype=dtype).view(np.recarray)


def optional_field(record, name: str) -> float:
    """``record[name]``, or 0.0 if the record has no such field (``name`` a string constant).

    For a kernel that one source compiles for two record layouts: a 3-D flight's state records carry the
    lateral fields (y, chi, phi, ...) that a 2-D flight's lack, and the 2-D flight reads them as 0.0 (wings
    level, on course 0, on y = 0).  Compiled, the choice is made once when the caller is typed (an ``overload``
    on the record's fields), so it costs nothing per call."""
    names = record.dtype.names or ()
    return float(record[name]) if name in names else 0.0


@overload(optional_field, jit_options={"error_model": "numpy"})
def _optional_field(record, name):
    if not isinstance(name, types.StringLiteral):
        return None
    field = name.literal_value
    if isinstance(record, types.Record) and field in record.fields:

        def present(record, name):
            return record[field]

        return present

    def absent(record, name):
        return 0.0

    return absent
