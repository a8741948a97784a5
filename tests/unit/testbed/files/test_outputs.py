"""Where a command writes (`testbed.files.writing`): checked before the work, one run per folder, files whole."""

from __future__ import annotations

import errno
import json
import math
import os

import pytest

from controller.errors import ConfigError
from testbed.files.writing import (
    OutputError,
    clear_previous_run,
    prepare_output_dir,
    prepare_output_file,
    run_files,
    write_json_atomic,
    write_text_atomic,
)
from tests.unit.testbed.refusals import refused


def test_a_new_folder_is_created_and_proved_writable(tmp_path):
    out = prepare_output_dir(tmp_path / "a" / "b")
    assert out.is_dir() and list(out.iterdir()) == []  # the probe file is gone


def test_paths_that_cannot_be_a_folder_are_the_users_mistake(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    assert "exists and is a file, not a folder" in refused(ConfigError, prepare_output_dir, f)
    assert "is a device" in refused(ConfigError, prepare_output_dir, "/dev/null")
    assert "is a file, not a folder" in refused(ConfigError, prepare_output_dir, f / "sub")
    assert "the filesystem allows at most" in refused(ConfigError, prepare_output_dir, tmp_path / ("a" * 300))


def test_a_folder_the_system_will_not_create_is_refused_in_one_line():
    # /proc refuses new entries (ENOENT): the path is wrong; /sys is read-only or refuses (EPERM, EROFS): the
    # environment's.  Either way one line, naming the path, and nothing written.
    for path in ("/proc/formation-test", "/sys/formation-test"):
        with pytest.raises((ConfigError, OutputError)) as exc:
            prepare_output_dir(path)
        assert path in str(exc.value) and "\n" not in str(exc.value)


def test_an_output_file_is_checked_without_being_written(tmp_path):
    assert prepare_output_file(tmp_path / "bench.json", "--json") == tmp_path / "bench.json"
    assert not (tmp_path / "bench.json").exists()
    assert "is a folder, not a file" in refused(ConfigError, prepare_output_file, tmp_path, "--json")
    assert "does not exist" in refused(ConfigError, prepare_output_file, tmp_path / "no" / "x.json", "--json")
    # a device is never replaced by the rename of an atomic write
    assert "is a device, not a regular file" in refused(ConfigError, prepare_output_file, "/dev/null", "--json")


def test_a_rerun_removes_the_earlier_runs_files_only(tmp_path):
    (tmp_path / "plots").mkdir()
    (tmp_path / "plots" / "trajectory.png").write_bytes(b"png")
    (tmp_path / "log.csv").write_text("t\n")
    (tmp_path / "extra.csv").write_text("listed by the earlier run\n")
    (tmp_path / "notes.txt").write_text("the user's own\n")
    write_json_atomic(tmp_path / "summary.json", {"files": ["extra.csv", "log.csv", "../outside", "/etc/passwd"]})
    (tmp_path.parent / "outside").write_text("not below the folder\n")
    clear_previous_run(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]
    assert (tmp_path.parent / "outside").exists()


def test_a_folder_without_an_earlier_run_is_left_alone(tmp_path):
    (tmp_path / "plots").mkdir()  # the user's, not a run's: no summary.json, no log.csv
    clear_previous_run(tmp_path)
    assert (tmp_path / "plots").is_dir()


def test_atomic_writes_leave_the_old_file_when_they_fail(tmp_path):
    target = tmp_path / "summary.json"
    write_json_atomic(target, {"a": 1})
    assert json.loads(target.read_text()) == {"a": 1} and run_files(tmp_path) == ["summary.json"]
    blocked = tmp_path / "blocked"
    blocked.mkdir()
    (blocked / "x").write_text("a folder cannot be replaced by a file")
    with pytest.raises((ConfigError, OutputError)):
        write_text_atomic(blocked, "text")
    assert (blocked / "x").exists() and [p for p in os.listdir(tmp_path) if p.startswith(".")] == []


def test_json_holds_no_nan_or_infinity(tmp_path):
    """NaN and +-inf are not JSON (a strict reader such as ``json.loads(..., parse_constant=...)`` or any other
    language's refuses ``NaN``): every JSON file is written with them as null, at any depth, other values as
    they were."""
    target = tmp_path / "summary.json"
    data = {"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf}], "d": (2, "x"), "e": 0.1, "f": None, "g": True}
    write_json_atomic(target, data)
    text = target.read_text()

    def refuse(name: str):
        raise AssertionError(f"{name} in the file")

    back = json.loads(text, parse_constant=refuse)
    assert back == {"a": None, "b": [1.0, None, {"c": None}], "d": [2, "x"], "e": 0.1, "f": None, "g": True}
    assert data["a"] != data["a"] and data["b"][1] == math.inf  # the caller's mapping is untouched


@pytest.mark.parametrize("failure", [OSError(errno.ENOSPC, "No space left on device"), KeyboardInterrupt()])
def test_a_failed_atomic_write_leaves_no_temporary_file(tmp_path, monkeypatch, failure):
    """A full disk (ENOSPC at the sync, where a full disk shows) or an interruption in the middle of the write:
    the target is as it was and nothing else is left in the folder."""
    target = tmp_path / "summary.json"
    write_json_atomic(target, {"a": 1})

    def fail(fd):
        raise failure

    monkeypatch.setattr(os, "fsync", fail)
    with pytest.raises(OutputError if isinstance(failure, OSError) else KeyboardInterrupt) as info:
        write_json_atomic(target, {"a": 2})
    if isinstance(failure, OSError):
        assert "No space left on device" in str(info.value) and "\n" not in str(info.value)
    assert sorted(os.listdir(tmp_path)) == ["summary.json"] and json.loads(target.read_text()) == {"a": 1}
