"""Where a command writes: the output location checked before any work, one run per folder, files written whole.

* :func:`prepare_output_dir` checks and creates an output folder before anything is flown or computed:
  a path that names a file, a device, lies under a file, or has a name longer than the filesystem allows
  is the user's mistake (:class:`ConfigError`, exit 2); a folder that cannot be created or written
  (read-only, permission, ``/proc``) is the environment's (:class:`OutputError`, exit 3).
* :func:`clear_previous_run` removes an earlier run's files from that folder before a new run writes,
  ``summary.json`` first, so a folder never mixes two runs; only the files this tool writes are removed.
* :func:`atomic_output` is where a file is written whole or not at all: a temporary file beside it, renamed
  onto it when complete, removed when anything (an interrupt included) stops the writing first;
  :func:`write_text_atomic` writes a text so: a reader never sees half a ``summary.json``.
* :func:`output_error` turns an ``OSError`` while writing into one :class:`OutputError` line.

Light on purpose (standard library and ``controller.errors`` only): the command line checks its outputs
before it loads anything heavy.  The policy as a whole is in docs/errors.md.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import secrets
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from controller.errors import ConfigError, FormationError
from testbed.files.reading import printable

__all__ = [
    "OutputError",
    "output_error",
    "prepare_output_dir",
    "prepare_output_file",
    "clear_previous_run",
    "remove_output",
    "run_files",
    "atomic_output",
    "temporary_name",
    "write_text_atomic",
    "write_json_atomic",
    "json_safe",
    "RUN_FILES",
]

RUN_FILES = ("summary.json", "log.csv", "scenario.resolved.yaml", "plots", "flight.txt.acmi")
"""What ``formation run`` writes into its folder; removed in this order before a rerun (summary first)."""

_USER_ERRNOS = {errno.ENOENT, errno.ENOTDIR, errno.ENAMETOOLONG, errno.EEXIST, errno.EISDIR, errno.ELOOP}
"""errno values that mean the path itself is wrong (the user's to fix: exit 2); any other is the
environment's (exit 3)."""


class OutputError(FormationError):
    """The environment refused to store a result: read-only, no permission, full, an I/O error (exit 3)."""


def _kind(mode: int) -> str:
    if stat.S_ISREG(mode):
        return "a file"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a pipe"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a folder"


def output_error(exc: OSError, path: Path | str, doing: str, what: str = "") -> Exception:
    """The one-line error for ``exc`` raised while ``doing`` (e.g. ``"write the log"``) at ``path``:
    a :class:`ConfigError` when the path itself is wrong, else an :class:`OutputError`."""
    reason = exc.strerror or str(exc)
    head = f"{what} = {str(path)!r}" if what else printable(path)
    if exc.errno in _USER_ERRNOS:
        return ConfigError(f"{head}: cannot {doing}: {reason}")
    return OutputError(f"{head}: cannot {doing}: {reason}")


def _check_names(path: Path, what: str) -> None:
    limit = 255
    try:
        limit = os.pathconf(_existing_ancestor(path), "PC_NAME_MAX")
    except (OSError, ValueError):
        pass
    for part in path.parts:
        if len(os.fsencode(part)) > limit:
            raise ConfigError(
                f"{what} = {str(path)!r}: the name {part[:20]!r}... is {len(part)} characters; the filesystem allows "
                f"at most {limit}"
            )


def _existing_ancestor(path: Path) -> Path:
    p = path.absolute()
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def prepare_output_dir(path: Path | str, what: str = "--out") -> Path:
    """Check that ``path`` can be the output folder, create it (and its parents) and prove it writable.

    Raises:
        ConfigError: ``path`` exists and is not a folder, lies under a file, or has a name too long.
        OutputError: the folder cannot be created or written (read-only, permission, a pseudo-filesystem).
    """
    path = Path(path)
    _check_names(path, what)
    if os.path.lexists(path) and not path.is_dir():
        raise ConfigError(f"{what} = {str(path)!r}: exists and is {_kind(os.stat(path).st_mode)}, not a folder")
    ancestor = _existing_ancestor(path)
    if not ancestor.is_dir():
        kind = _kind(os.stat(ancestor).st_mode)
        raise ConfigError(f"{what} = {str(path)!r}: {str(ancestor)!r} is {kind}, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise output_error(exc, path, "create the folder", what) from None
    try:
        fd, probe = tempfile.mkstemp(dir=path, prefix=".formation-probe-")
        try:
            os.write(fd, b"x")
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise output_error(exc, path, "write into the folder", what) from None
    return path


def prepare_output_file(path: Path | str, what: str) -> Path:
    """Check that the file ``path`` can be written (its folder exists and is writable, it is not a folder)
    before the work that produces it; nothing is written to ``path`` itself."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{what} = {str(path)!r}: is a folder, not a file")
    if os.path.lexists(path) and not stat.S_ISREG(os.stat(path).st_mode):  # a rename would replace a device
        raise ConfigError(f"{what} = {str(path)!r}: exists and is {_kind(os.stat(path).st_mode)}, not a regular file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(f"{what} = {str(path)!r}: its folder {str(parent)!r} does not exist")
    prepare_output_dir(parent, what)
    return path


def _listed_files(folder: Path) -> list[str]:
    """The files an earlier ``summary.json`` in ``folder`` says belong to its run (plain relative names)."""
    try:
        listed = json.loads((folder / "summary.json").read_text(encoding="utf-8")).get("files", [])
    except (OSError, ValueError, AttributeError):
        return []
    if not isinstance(listed, list):
        return []
    names = []
    for name in listed:
        if isinstance(name, str) and name and not Path(name).is_absolute() and ".." not in Path(name).parts:
            names.append(name)
    return names


def clear_previous_run(folder: Path, names: Iterable[str] = RUN_FILES) -> None:
    """Remove an earlier run's files from ``folder``: ``summary.json`` first, then the files it lists, then
    ``names``.  Anything else in the folder stays, and a folder that holds no earlier run (no
    ``summary.json``, no ``log.csv``) is left as it is.

    Raises:
        OutputError: a file cannot be removed.
    """
    folder = Path(folder)
    listed = _listed_files(folder)
    if not listed and not any(os.path.lexists(folder / n) for n in ("summary.json", "log.csv")):
        return  # not an earlier run's folder: nothing here is ours
    ordered = ["summary.json", *listed, *names]
    for name in dict.fromkeys(ordered):
        remove_output(folder / name, "remove the earlier run's file")


def remove_output(target: Path, doing: str) -> None:
    """Remove ``target`` if it exists: a folder with its contents, a file or a link (not what it points to).

    Raises:
        OutputError: it cannot be removed (``doing`` says what for, in the line).
    """
    try:
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        elif os.path.lexists(target):
            target.unlink()
    except OSError as exc:
        raise output_error(exc, target, doing) from None


def run_files(folder: Path, names: Iterable[str] = RUN_FILES) -> list[str]:
    """The files of a run in ``folder``, relative and sorted: each of ``names`` that is a file, and every file
    under each that is a folder (what the run's ``summary.json`` lists; a user's own files beside them are
    not the run's, so a later rerun leaves them)."""
    folder = Path(folder)
    found = []
    for name in names:
        target = folder / name
        if target.is_file():
            found.append(name)
        elif target.is_dir():
            found += [
                str(p.relative_to(folder)) for p in target.rglob("*") if p.is_file() and not p.name.startswith(".")
            ]
    return sorted(found)


def temporary_name(path: Path | str | os.PathLike) -> Path:
    """A fresh temporary name beside ``path`` for :func:`atomic_output`: hidden, ``.<name>.tmp-<pid>-<random>``,
    ending in ``path``'s own suffix (a writer that picks the format by the suffix, ffmpeg or Pillow, still does)."""
    path = Path(path)
    return path.with_name(f".{path.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}{path.suffix}")


@contextlib.contextmanager
def atomic_output(path: Path | str | os.PathLike) -> Iterator[Path]:
    """Write ``path`` whole or not at all: the block writes the temporary file it is given (created empty, in
    ``path``'s folder, :func:`temporary_name`), which is renamed onto ``path`` when the block ends normally.  When
    anything stops the block first (an error, Ctrl-C, SIGTERM) the temporary file is removed and ``path`` is as it
    was: an earlier file of that name stays untouched, and no partial file ever has the name.

    Raises:
        OSError: from the block, or the temporary file cannot be created or renamed (the caller names it, e.g.
        with :func:`output_error`).
    """
    path = Path(path)
    tmp = temporary_name(path)
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))  # the umask's mode, as open() gives
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_text_atomic(path: Path | str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (:func:`atomic_output`): the temporary file is removed
    whatever stops the write (a full disk, a file size limit, an interruption).

    Raises:
        OutputError (or ConfigError for a wrong path): the file could not be written; ``path`` is then as
        it was.
    """
    path = Path(path)
    try:
        with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    except OSError as exc:
        raise output_error(exc, path, "write") from None


def json_safe(data: Any) -> Any:
    """``data`` with every float that JSON cannot hold (NaN, +-inf) replaced by None (``null``), in mappings,
    lists and tuples at any depth; everything else as it is."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: json_safe(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [json_safe(v) for v in data]
    return data


def write_json_atomic(path: Path | str | os.PathLike, data: Any) -> None:
    """:func:`write_text_atomic` of ``data`` as indented JSON with a final newline; NaN and infinities are
    written as ``null`` (:func:`json_safe`: ``NaN`` is not JSON, and strict readers refuse it)."""
    write_text_atomic(path, json.dumps(json_safe(data), indent=2, allow_nan=False) + "\n")
