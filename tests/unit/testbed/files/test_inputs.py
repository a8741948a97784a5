"""Reading what a user hands the testbed (`testbed.files.reading`): files by name and YAML within limits."""

from __future__ import annotations

import os

import pytest

from controller.errors import ConfigError
from testbed.files import reading as inputs
from testbed.files.reading import MAX_YAML_ALIASES, MAX_YAML_DEPTH, parse_yaml, read_input_text
from tests.unit.testbed.refusals import refused


def test_a_regular_file_is_read(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("name: x\n", encoding="utf-8")
    assert read_input_text(p, "scenario file", 100) == "name: x\n"


def test_what_is_not_a_readable_regular_file_is_refused_by_name(tmp_path):
    assert "No such file" in refused(ConfigError, read_input_text, tmp_path / "missing.yaml", "scenario file", 100)
    assert "it is a folder" in refused(ConfigError, read_input_text, tmp_path, "scenario file", 100)
    assert "character device" in refused(
        ConfigError, read_input_text, "/dev/zero", "scenario file", 100
    )  # would never end
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert "a pipe" in refused(ConfigError, read_input_text, fifo, "scenario file", 100)
    big = tmp_path / "big.yaml"
    big.write_bytes(b"x" * 101)
    assert "101 bytes; at most 100" in refused(ConfigError, read_input_text, big, "scenario file", 100)
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"name: caf\xe9\n")
    assert "not UTF-8" in refused(ConfigError, read_input_text, latin, "scenario file", 100)


def test_nesting_beyond_the_limit_is_refused_with_its_line():
    ok = "a: " + "[" * (MAX_YAML_DEPTH - 1) + "]" * (MAX_YAML_DEPTH - 1)
    assert parse_yaml(ok, "s.yaml") is not None
    text = refused(ConfigError, parse_yaml, "name: x\nf: " + "[" * 5000 + "]" * 5000, "s.yaml")  # RecursionError before
    assert text.startswith("s.yaml:2:") and f"nested deeper than {MAX_YAML_DEPTH}" in text


def test_too_many_aliases_are_refused():
    body = "a: &a 1\nb: [" + ", ".join(["*a"] * (MAX_YAML_ALIASES + 1)) + "]\n"
    assert f"more than {MAX_YAML_ALIASES} aliases" in refused(ConfigError, parse_yaml, body, "s.yaml")


def test_an_alias_bomb_is_refused_before_anything_is_built(monkeypatch):
    # nine levels of nine: 9^9 = 387 million leaves from 400 bytes
    lines = ['l0: &l0 ["x","x","x","x","x","x","x","x","x"]']
    for k in range(1, 9):
        lines.append(f"l{k}: &l{k} [" + ",".join([f"*l{k - 1}"] * 9) + "]")
    bomb = "\n".join(lines) + "\n"

    def never(*args, **kwargs):
        raise AssertionError("the document was constructed")

    monkeypatch.setattr(inputs._Loader, "construct_document", never)
    assert "expand it past" in refused(ConfigError, parse_yaml, bomb, "bomb.yaml")


def test_a_small_shared_alias_is_accepted():
    data = parse_yaml("base: &b {k: 1}\nx: *b\ny: *b\n", "s.yaml")
    assert data == {"base": {"k": 1}, "x": {"k": 1}, "y": {"k": 1}}


def test_duplicate_keys_and_bad_yaml_name_the_place():
    assert "duplicate key 'name' (first given on line 1)" in refused(
        ConfigError, parse_yaml, "name: a\nname: b\n", "s.yaml"
    )
    assert refused(ConfigError, parse_yaml, "a: [1, 2\n", "s.yaml").startswith("s.yaml:")


def test_an_integer_beyond_pythons_digit_limit_is_refused():
    assert "digits" in refused(ConfigError, parse_yaml, "seed: " + "9" * 5000 + "\n", "s.yaml")


def test_only_safe_tags():
    with pytest.raises(ConfigError) as exc:
        parse_yaml("!!python/object/apply:os.system ['true']\n", "s.yaml")
    assert "python/object" in str(exc.value)
