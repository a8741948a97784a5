"""Field paths into a scenario's mapping: ``controller.position_law``, ``followers[1].airspeed_mps``,
``followers[*].position_m`` (a sweep's grid and random draws, :mod:`testbed.campaigns.sweep_file`).

A path is the Python expression that reads the value, as in every error message of the schema
(:mod:`testbed.scenario.schema`): names joined by dots, list items by 0-based ``[i]``; ``[*]`` stands for every item
of a list.  Paths act on the scenario file's own mapping (after its ``base:`` files are merged in), not on
the resolved scenario, so that what the resolution derives (bounds from the formation, the graph) follows
the changed fields.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from controller.errors import ConfigError

__all__ = ["FieldPath", "parse_path", "concrete_paths", "get_value", "with_value"]

_STEP = re.compile(r"\.?([A-Za-z_][A-Za-z0-9_]*)|\[(\d+|\*)\]")
WILDCARD = -1
"""The index of ``[*]`` in a parsed path."""


@dataclass(frozen=True)
class FieldPath:
    """A parsed path: ``steps`` are names (str) and list indices (int, :data:`WILDCARD` for ``[*]``)."""

    text: str
    steps: tuple[str | int, ...]

    @property
    def has_wildcard(self) -> bool:
        return WILDCARD in self.steps

    @property
    def head(self) -> str:
        """The top-level field the path starts at."""
        return str(self.steps[0])

    def __str__(self) -> str:
        return self.text


def parse_path(text: Any, where: str) -> FieldPath:
    """``text`` as a :class:`FieldPath`; ``where`` names it in the one-line error (``grid``, ``random[0].field``)."""
    if not isinstance(text, str) or not text:
        raise ConfigError(f"{where} = {text!r}: must be a field path such as controller.position_law")
    steps: list[str | int] = []
    pos = 0
    while pos < len(text):
        m = _STEP.match(text, pos)
        if m is None or (pos == 0 and text.startswith(".")) or (pos > 0 and m.group(1) and text[pos] != "."):
            raise ConfigError(
                f"{where} = {text!r}: must be a field path: names joined by '.', list items as [0] or [*] "
                "(e.g. followers[1].airspeed_mps)"
            )
        name, index = m.group(1), m.group(2)
        steps.append(name if name is not None else (WILDCARD if index == "*" else int(index)))
        pos = m.end()
    if not isinstance(steps[0], str):
        raise ConfigError(f"{where} = {text!r}: a field path must start with a field name")
    return FieldPath(text, tuple(steps))


def _text(steps: tuple[str | int, ...]) -> str:
    out = ""
    for s in steps:
        out += f"[{s}]" if isinstance(s, int) else (f".{s}" if out else s)
    return out


def concrete_paths(path: FieldPath, data: Mapping[str, Any], where: str) -> tuple[FieldPath, ...]:
    """``path`` with every ``[*]`` replaced by each index of the list it stands for in ``data``."""
    found: list[tuple[str | int, ...]] = [()]
    for step in path.steps:
        nxt: list[tuple[str | int, ...]] = []
        for prefix in found:
            if step != WILDCARD:
                nxt.append((*prefix, step))
                continue
            items = get_value(data, FieldPath(_text(prefix), prefix), where)
            if not isinstance(items, list) or not items:
                raise ConfigError(f"{where} = {path.text!r}: {_text(prefix)} is not a list with items, [*] needs one")
            nxt.extend((*prefix, i) for i in range(len(items)))
        found = nxt
    return tuple(FieldPath(_text(steps), steps) for steps in found)


def get_value(data: Any, path: FieldPath, where: str) -> Any:
    """The value at ``path`` in ``data`` (no wildcard), or None where a mapping lacks the key."""
    node = data
    for step in path.steps:
        if node is None:
            return None
        if isinstance(step, str):
            if not isinstance(node, Mapping):
                raise ConfigError(f"{where} = {path.text!r}: {step} is read from a value that is not a mapping")
            node = node.get(step)
        else:
            if not isinstance(node, list) or not 0 <= step < len(node):
                raise ConfigError(f"{where} = {path.text!r}: index {step} is outside the list")
            node = node[step]
    return node


def with_value(data: Mapping[str, Any], path: FieldPath, value: Any, where: str) -> dict[str, Any]:
    """A copy of ``data`` with ``value`` at ``path`` (no wildcard).  Missing mappings on the way, or ``null``
    ones (``realism: null``), are created; a list index must exist."""
    out: dict[str, Any] = copy.deepcopy(dict(data))
    node: Any = out
    for k, step in enumerate(path.steps):
        last = k == len(path.steps) - 1
        if isinstance(step, str):
            if not isinstance(node, dict):
                raise ConfigError(f"{where} = {path.text!r}: {step} is set in a value that is not a mapping")
            if last:
                node[step] = copy.deepcopy(value)
            else:
                if node.get(step) is None:
                    node[step] = {} if isinstance(path.steps[k + 1], str) else []
                node = node[step]
        else:
            if not isinstance(node, list) or not 0 <= step < len(node):
                raise ConfigError(f"{where} = {path.text!r}: index {step} is outside the list")
            if last:
                node[step] = copy.deepcopy(value)
            else:
                if node[step] is None:
                    node[step] = {}
                node = node[step]
    return out
