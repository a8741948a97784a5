"""Frozen dataclass trees from nested mappings (scenario YAML), and back to plain data.

:func:`build` turns a nested mapping (what ``yaml.safe_load`` returns) into an instance of a frozen
dataclass, field by field, following the dataclass's type hints:

=============================  ==============================================================
annotation                     accepted value
=============================  ==============================================================
nested dataclass               a mapping of its fields (or an instance of it)
``float``                      a finite int or float (an int is converted; a bool is refused)
``int``                        an int (not a bool, not a float)
``bool``                       ``true`` / ``false``
``str``                        a string
``Literal["a", "b"]``          one of the listed values (same type: ``1`` is not ``True``)
``X | None``                   ``null`` or what ``X`` accepts
``tuple[X, Y]``                a list (or tuple) of exactly that many items
``tuple[X, ...]``              a list (or tuple) of any length
=============================  ==============================================================

Missing fields keep the value they have in the *default of the enclosing object*: a mapping
``{"position": {"k11": 1.0}}`` for :class:`controller.formation_controller.ControllerParams`
changes only ``k11`` of the controller's default position-law gains (not the class defaults of
``PositionLawParams``, which are the paper's printed gains).  At the top level, and below a field
whose default is ``None``, missing fields take the dataclass's own defaults.  Fields declared with
``field(init=False)`` are derived and never read.

Every refusal is one :class:`~controller.errors.ConfigError` line::

    <source>: <dotted.field.path> = <value!r>: <what is allowed>

e.g. ``scenarios/x.yaml: controller.position.k11 = -1: ...``.  List items are written with
0-based indices, so the path is also the Python expression that reads the value
(``scenario.followers[1].slot_m``).  When a dataclass's own ``__post_init__`` refuses the values
(``ConfigError`` or ``ValueError``), the field is found by trying each given field alone on top of
the defaults; if no single field is to blame the whole mapping is named.

:func:`to_plain` goes the other way (dataclass -> dict, tuple / ndarray -> list), so that
``build(type(obj), to_plain(obj)) == obj`` for every tree :func:`build` accepts.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import sys
import types
import typing
from collections.abc import Mapping
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

import numpy as np

from controller.errors import ConfigError

__all__ = ["build", "to_plain", "config_error", "describe_type", "leaf_paths"]

T = typing.TypeVar("T")

_MAX_REPR = 120
_NONE = type(None)
_FLOAT_TEXT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^[-+]?\.?(inf|nan)$", re.IGNORECASE)


# ----------------------------------------------------------------------------------------------------------
# messages
# ----------------------------------------------------------------------------------------------------------


MAX_MAGNITUDE = 1e9
"""Largest magnitude of any number in a scenario: far beyond every physical field (positions are metres,
rates hertz), small enough that sums and squares of fields stay finite, so no later check is fooled by an
overflow (docs/errors.md)."""
MAX_INTEGER = 2**63 - 1
"""Largest magnitude of an integer field (it must fit numpy's int64)."""


def _short_repr(value: Any) -> str:
    try:
        text = repr(value)
    except ValueError:  # an integer beyond sys.get_int_max_str_digits()
        text = f"<an integer of over {sys.get_int_max_str_digits()} digits>"
    return text if len(text) <= _MAX_REPR else text[: _MAX_REPR - 3] + "..."


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def config_error(source: str, path: str, value: Any, allowed: str, kind: type[Exception] = ConfigError) -> Exception:
    """The one-line error ``"<source>: <path> = <value!r>: <allowed>"`` (not raised: ``raise config_error(...)``).

    ``source`` empty: no ``"<source>: "`` prefix; ``path`` empty: ``<root>``.  Long values are cut to
    120 characters; newlines in ``allowed`` become spaces.
    """
    prefix = f"{source}: " if source else ""
    return kind(f"{prefix}{path or '<root>'} = {_short_repr(value)}: {_one_line(allowed)}")  # repr has no newline


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def describe_type(tp: Any) -> str:
    """A short English description of what :func:`build` accepts for annotation ``tp``."""
    origin = get_origin(tp)
    if origin is Union or origin is types.UnionType:
        args = get_args(tp)
        parts = [describe_type(a) for a in args if a is not _NONE]
        text = " or ".join(parts)
        return text + " or null" if _NONE in args else text
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_plural(args[0])}"
        if not args:
            return "an empty list"
        if len(set(args)) == 1:
            return f"a list of {len(args)} {_plural(args[0])}"
        return f"a list of {len(args)} items ({', '.join(describe_type(a) for a in args)})"
    if tp is float:
        return "a finite number"
    if tp is int:
        return "an integer"
    if tp is bool:
        return "true or false"
    if tp is str:
        return "a string"
    if _is_dataclass_type(tp):
        return f"a mapping of {tp.__name__} fields ({', '.join(_init_names(tp))})"
    if tp is Any:
        return "anything"
    return repr(tp)


def _plural(tp: Any) -> str:
    return {float: "finite numbers", int: "integers", bool: "booleans", str: "strings"}.get(
        tp, f"items, each {describe_type(tp)}"
    )


# ----------------------------------------------------------------------------------------------------------
# dataclass introspection
# ----------------------------------------------------------------------------------------------------------


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    """Resolved annotations (the modules use ``from __future__ import annotations``), cached."""
    hints = _HINTS.get(cls)
    if hints is None:
        hints = get_type_hints(cls)
        _HINTS[cls] = hints
    return hints


def _init_fields(cls: type) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(cls) if f.init]


def _init_names(cls: type) -> list[str]:
    return [f.name for f in _init_fields(cls)]


def _field_default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


# ----------------------------------------------------------------------------------------------------------
# build
# ----------------------------------------------------------------------------------------------------------


def build(cls: type[T], data: Any, path: str = "", source: str = "", *, base: Any = None) -> T:
    """An instance of the frozen dataclass ``cls`` from the nested mapping ``data``.

    Args:
        cls: a dataclass type.
        data: a mapping of field names to values (nested mappings for nested dataclasses).
        path: dotted path of ``data`` inside the whole document, for messages ("" = the root).
        source: what the document is (a file name), for messages ("" = no prefix).
        base: an instance of ``cls`` whose values missing fields take; None = the class defaults.

    Raises:
        ConfigError: one line naming ``source``, the field path, the value and what is allowed, for an
            unknown key, a missing required field, a value of the wrong type, a non-finite float, or a
            value the dataclass's ``__post_init__`` refuses.
        TypeError: ``cls`` is not a dataclass or uses an annotation this module does not support.
    """
    if not _is_dataclass_type(cls):
        raise TypeError(f"build: {cls!r} is not a dataclass type")
    return _build_dataclass(cls, data, path, source, base, nullable=False)


def _build_dataclass(cls: type, data: Any, path: str, source: str, base: Any, nullable: bool) -> Any:
    if isinstance(data, cls):
        return data
    if not isinstance(data, Mapping):
        allowed = "must be " + describe_type(cls) + (" or null" if nullable else "")
        raise config_error(source, path, data, allowed)
    hints = _hints(cls)
    fields = _init_fields(cls)
    names = [f.name for f in fields]
    for key, value in data.items():
        if not isinstance(key, str) or key not in names:
            raise config_error(
                source, _join(path, str(key)), value, f"unknown field of {cls.__name__}; allowed: {', '.join(names)}"
            )
    if base is not None and not isinstance(base, cls):
        base = None
    kwargs: dict[str, Any] = {}
    reference: dict[str, Any] = {}  # what each field is when it is not given (for finding a culprit)
    for f in fields:
        default = getattr(base, f.name) if base is not None else _field_default(f)
        if f.name in data:
            kwargs[f.name] = _build_value(
                hints[f.name],
                data[f.name],
                _join(path, f.name),
                source,
                default if default is not dataclasses.MISSING else None,
            )
        elif default is not dataclasses.MISSING:
            kwargs[f.name] = default
        else:
            raise ConfigError(
                _one_line(
                    f"{source + ': ' if source else ''}{_join(path, f.name)} is missing: "
                    f"required, {describe_type(hints[f.name])}"
                )
            )
        reference[f.name] = kwargs[f.name] if default is dataclasses.MISSING else default
    try:
        return cls(**kwargs)
    except ValueError as exc:  # ConfigError is a ValueError
        raise _post_init_error(cls, data, kwargs, reference, path, source, exc) from None


def _post_init_error(
    cls: type, data: Mapping, kwargs: dict, reference: dict, path: str, source: str, exc: Exception
) -> Exception:
    """Blame the first given field that the dataclass refuses on its own, else the whole mapping."""
    kind = type(exc) if isinstance(exc, ConfigError) else ConfigError
    try:
        cls(**reference)
        reference_ok = True
    except (ValueError, TypeError):
        reference_ok = False
    if reference_ok:
        for name in (n for n in _init_names(cls) if n in data):
            try:
                cls(**{**reference, name: kwargs[name]})
            except ValueError as single:
                return config_error(
                    source,
                    _join(path, name),
                    data[name],
                    _allowed_text(str(single), name),
                    kind=type(single) if isinstance(single, ConfigError) else ConfigError,
                )
    return config_error(source, path, dict(data), _one_line(str(exc)), kind=kind)


def _allowed_text(message: str, name: str) -> str:
    """Drop a leading ``"... name = value: "`` from a dataclass's own message (the caller names the field)."""
    message = _one_line(message)
    match = re.match(rf"^(?:.*?\b)?{re.escape(name)} = .*?: (.+)$", message)
    return match.group(1) if match else message


def _build_value(tp: Any, value: Any, path: str, source: str, base: Any, nullable: bool = False) -> Any:
    origin = get_origin(tp)
    if origin is Union or origin is types.UnionType:
        return _build_union(tp, value, path, source, base)
    if tp is Any:
        return value
    if _is_dataclass_type(tp):
        return _build_dataclass(tp, value, path, source, base, nullable)
    shown = (describe_type(tp) + " or null") if nullable else describe_type(tp)
    if origin is Literal:
        for option in get_args(tp):
            if type(value) is type(option) and value == option:
                return option
        raise config_error(source, path, value, f"must be {shown}")
    if origin is tuple:
        return _build_tuple(tp, value, path, source, shown)
    if tp is bool:
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        raise config_error(source, path, value, f"must be {shown}")
    if tp is int:
        if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)):
            if abs(int(value)) > MAX_INTEGER:
                raise config_error(source, path, value, f"must be {shown} of magnitude at most 2^63 - 1")
            return int(value)
        raise config_error(source, path, value, f"must be {shown}")
    if tp is float:
        if isinstance(value, (bool, np.bool_)):
            raise config_error(source, path, value, f"must be {shown}, not a boolean")
        if isinstance(value, numbers.Real):
            try:
                number = float(value)
            except OverflowError:  # an integer of hundreds of digits
                number = math.inf
            if not (math.isfinite(number) and abs(number) <= MAX_MAGNITUDE):
                raise config_error(source, path, value, f"must be {shown} of magnitude at most {MAX_MAGNITUDE:g}")
            return number
        if isinstance(value, str) and _FLOAT_TEXT.match(value.strip()):
            raise config_error(
                source, path, value, f"must be {shown}, not text (YAML 1.1 reads 1e-3 as text: write 1.0e-3)"
            )
        raise config_error(source, path, value, f"must be {shown}")
    if tp is str:
        if isinstance(value, str):
            return value
        raise config_error(source, path, value, f"must be {shown}")
    raise TypeError(f"build: unsupported annotation {tp!r} at {path or '<root>'}")


def _build_union(tp: Any, value: Any, path: str, source: str, base: Any) -> Any:
    args = get_args(tp)
    nullable = _NONE in args
    if value is None:
        if nullable:
            return None
        raise config_error(source, path, value, f"must be {describe_type(tp)}")
    arms = [a for a in args if a is not _NONE]
    if len(arms) == 1:
        return _build_value(arms[0], value, path, source, base, nullable=nullable)
    for arm in arms:
        try:
            return _build_value(arm, value, path, source, base)
        except ConfigError:
            continue
    raise config_error(source, path, value, f"must be {describe_type(tp)}")


def _build_tuple(tp: Any, value: Any, path: str, source: str, shown: str) -> tuple:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        raise config_error(source, path, value, f"must be {shown}")
    args = get_args(tp)
    if len(args) == 2 and args[1] is Ellipsis:
        item_types = [args[0]] * len(value)
    else:
        if len(value) != len(args):
            raise config_error(source, path, value, f"must be {shown} (got {len(value)})")
        item_types = list(args)
    return tuple(_build_value(t, v, f"{path}[{i}]", source, None) for i, (t, v) in enumerate(zip(item_types, value)))


# ----------------------------------------------------------------------------------------------------------
# back to plain data
# ----------------------------------------------------------------------------------------------------------


def to_plain(obj: Any) -> Any:
    """``obj`` as plain YAML/JSON data: dataclass -> dict of its init fields (in declaration order; a field whose
    metadata has ``omit_if_none`` is left out while it is None), tuple / list / ndarray -> list, numpy scalar ->
    Python scalar; dicts keep their keys.

    Raises:
        TypeError: a value that has no plain form.
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {
            f.name: to_plain(getattr(obj, f.name))
            for f in _init_fields(type(obj))
            if not (f.metadata.get("omit_if_none") and getattr(obj, f.name) is None)
        }
    if isinstance(obj, Mapping):
        return {k: to_plain(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return to_plain(obj.tolist())
    if isinstance(obj, (list, tuple)):
        return [to_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    raise TypeError(f"to_plain: no plain form for {type(obj).__name__} {obj!r}")


def leaf_paths(cls: type, prefix: str = "") -> list[tuple[str, Any]]:
    """Every leaf field of the dataclass tree ``cls`` as (dotted path, annotation), in declaration order.

    A field whose type is a dataclass (or ``dataclass | None``) is descended into; tuples of dataclasses
    are written ``name[]``.  Used to document the schema and to check that the documentation is complete.
    """
    out: list[tuple[str, Any]] = []
    hints = _hints(cls)
    for f in _init_fields(cls):
        tp = hints[f.name]
        path = _join(prefix, f.name)
        inner = _dataclass_inside(tp)
        if inner is not None:
            out.extend(leaf_paths(inner, path + ("[]" if get_origin(tp) is tuple else "")))
        else:
            out.append((path, tp))
    return out


def _dataclass_inside(tp: Any) -> type | None:
    if _is_dataclass_type(tp):
        return tp
    origin = get_origin(tp)
    if origin is Union or origin is types.UnionType:
        arms = [a for a in get_args(tp) if a is not _NONE]
        if len(arms) == 1 and _is_dataclass_type(arms[0]):
            return arms[0]
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis and _is_dataclass_type(args[0]):
            return args[0]
    return None
