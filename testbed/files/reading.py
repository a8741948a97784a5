"""Reading what a user hands the testbed: files by name and YAML documents, with limits that refuse fast.

Every input file goes through :func:`read_input_text`: it must exist, be a regular file (not a folder, a
device or a pipe, which could be read without end) and be at most its size limit, checked before it is
read; it is then read with the limit as a bound.  Every YAML document goes through :func:`parse_yaml`,
which refuses, before any Python object is built, a document nested deeper than ``MAX_YAML_DEPTH``, with
more than ``MAX_YAML_ALIASES`` aliases, or whose aliases would expand it past ``MAX_YAML_NODES`` nodes
(the "billion laughs" bomb: 412 bytes that expand to millions of nodes), and a key given twice in one
mapping (PyYAML keeps the last one silently).  Each refusal is one :class:`ConfigError` line naming the
file and, where there is one, the line and column.

This module imports only the standard library, PyYAML and ``controller.errors``, so that the command
line refuses a bad file before it loads numba, JSBSim or the plots (docs/errors.md).
"""

from __future__ import annotations

import os
import stat
from typing import Any

import yaml

from controller.errors import ConfigError

__all__ = [
    "MAX_SCENARIO_BYTES",
    "MAX_YAML_DEPTH",
    "MAX_YAML_ALIASES",
    "MAX_YAML_NODES",
    "printable",
    "check_input_file",
    "read_input_text",
    "parse_yaml",
    "read_yaml_file",
]

MAX_SCENARIO_BYTES = 4_000_000
"""Largest scenario or resolved-scenario file [bytes]; a 256-follower scenario is about 40 kB."""
MAX_YAML_DEPTH = 32
"""Deepest nesting of mappings and lists in a YAML document (a scenario nests 5 deep)."""
MAX_YAML_ALIASES = 1_000
"""Most aliases (*name) in one YAML document."""
MAX_YAML_NODES = 1_000_000
"""Most nodes of a YAML document once its aliases are expanded (a 256-follower scenario has about 5,000)."""


def printable(path: str | os.PathLike) -> str:
    """``path`` as messages show it: as given, or quoted with escapes when it holds a character that would
    break the message's one line (a newline, NEL, a control character)."""
    text = os.fspath(path)
    text = text if isinstance(text, str) else os.fsdecode(text)
    return text if text.isprintable() else repr(text)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a pipe"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def check_input_file(path: str | os.PathLike, what: str, max_bytes: int) -> int:
    """The size [bytes] of the input file ``path``, after checking it exists, is a regular file and is at
    most ``max_bytes``; one :class:`ConfigError` line otherwise (as :func:`read_input_text`)."""
    shown = printable(path)
    try:
        info = os.stat(path)
    except OSError as exc:
        raise ConfigError(f"{shown}: cannot read the {what}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        raise ConfigError(f"{shown}: cannot read the {what}: it is {_kind(info.st_mode)}, not a regular file")
    if info.st_size > max_bytes:
        raise ConfigError(f"{shown}: the {what} is {info.st_size:,} bytes; at most {max_bytes:,} are read")
    if not os.access(path, os.R_OK):
        raise ConfigError(f"{shown}: cannot read the {what}: Permission denied")
    return info.st_size


def read_input_text(path: str | os.PathLike, what: str, max_bytes: int) -> str:
    """The text of the input file ``path`` (UTF-8), refused in one line when it cannot be one.

    Args:
        path: the file the user named.
        what: how messages call it, e.g. ``"scenario file"``.
        max_bytes: the largest size accepted [bytes].

    Raises:
        ConfigError: missing, not a regular file (named: a folder, a device, a pipe), larger than
            ``max_bytes``, unreadable (permission) or not UTF-8.
    """
    shown = printable(path)
    check_input_file(path, what, max_bytes)
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise ConfigError(f"{shown}: cannot read the {what}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:  # it grew since the stat
        raise ConfigError(f"{shown}: the {what} is over {max_bytes:,} bytes; at most {max_bytes:,} are read")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{shown}: the {what} is not UTF-8 text (byte {exc.start})") from None


class _LimitError(yaml.YAMLError):
    """A YAML document beyond the limits (raised while composing, so nothing is built)."""

    def __init__(self, message: str, mark: Any) -> None:
        super().__init__(message)
        self.problem = message
        self.problem_mark = mark
        self.context = None


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with the nesting and alias limits and unique keys (module docstring)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_YAML_ALIASES:
                raise _LimitError(f"more than {MAX_YAML_ALIASES} aliases", self.peek_event().start_mark)
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise _LimitError(f"nested deeper than {MAX_YAML_DEPTH} levels", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _construct_unique_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False) -> dict:
    # Only the keys written in this mapping count: a merge (<<: *anchor) may be overridden, as YAML intends.
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=deep)
        try:
            first = seen.get(key)
        except TypeError:  # unhashable key: let PyYAML report it
            break
        if first is not None:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first given on line {first + 1})", key_node.start_mark
            )
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping)


def _expanded_nodes(root: yaml.Node) -> int:
    """Nodes of the document with every alias expanded (each shared node counted once per reference)."""
    sizes: dict[int, int] = {}
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in sizes and not done:
            continue
        children: list[yaml.Node] = []
        if isinstance(node, yaml.SequenceNode):
            children = list(node.value)
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        if done:
            sizes[id(node)] = min(MAX_YAML_NODES + 1, 1 + sum(sizes[id(c)] for c in children))
        else:
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in sizes)
    return sizes[id(root)]


def parse_yaml(text: str, source: str) -> Any:
    """The Python value of the one YAML document ``text`` (safe tags only), within the limits.

    Raises:
        ConfigError: not valid YAML, a duplicate key, or beyond a limit: ``source:line:column: ...``.
    """
    loader = None
    try:
        loader = _Loader(text)  # its reader already refuses non-printable characters
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_nodes(node) > MAX_YAML_NODES:
            raise _LimitError(f"its aliases expand it past {MAX_YAML_NODES:,} nodes", node.start_mark)
        try:
            return loader.construct_document(node)
        except ValueError as exc:  # an integer beyond sys.get_int_max_str_digits(): PyYAML's int() refuses it
            raise ConfigError(f"{source}: refused: {_one_line(exc)}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark is not None else source
        problem = getattr(exc, "problem", None) or str(exc)
        context = getattr(exc, "context", None)
        detail = f"{context}, {problem}" if context else problem
        what = "refused" if isinstance(exc, _LimitError) else "not valid YAML"
        raise ConfigError(" ".join(f"{where}: {what}: {detail}".split())) from None
    finally:
        if loader is not None:
            loader.dispose()


def read_yaml_file(path: str | os.PathLike, what: str = "scenario file", max_bytes: int = MAX_SCENARIO_BYTES) -> Any:
    """:func:`parse_yaml` of :func:`read_input_text`; messages name the file as given."""
    return parse_yaml(read_input_text(path, what, max_bytes), printable(path))
