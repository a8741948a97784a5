"""Tests of testbed.scenario.schema: nested mappings -> frozen dataclass trees, and back."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pytest

from controller.errors import ConfigError
from controller.formation_controller import ControllerParams
from testbed.scenario.schema import build, config_error, leaf_paths, to_plain


class _Special(ConfigError):
    """A ConfigError subclass a dataclass may raise; build must keep the type."""


@dataclass(frozen=True)
class Inner:
    gain: float = 1.0
    limit: float | None = None
    mode: Literal["a", "b"] = "a"

    def __post_init__(self) -> None:
        if self.gain < 0.0:
            raise ConfigError(f"inner gain = {self.gain!r}: must be >= 0")
        if self.limit is not None and self.limit <= 0.0:
            raise _Special(f"limit must be > 0, got {self.limit}")


@dataclass(frozen=True)
class Pair:
    lo: float = 0.0
    hi: float = 1.0

    def __post_init__(self) -> None:
        if not self.lo < self.hi:
            raise ValueError(f"need lo < hi, got {self.lo}, {self.hi}")


@dataclass(frozen=True)
class Outer:
    count: int
    label: str = "x"
    flag: bool = False
    point: tuple[float, float] = (0.0, 0.0)
    ids: tuple[int, ...] = ()
    edges: tuple[tuple[int, int], ...] = ()
    inner: Inner = field(default_factory=lambda: Inner(gain=2.0, mode="b"))
    pair: Pair = field(default_factory=Pair)
    items: tuple[Inner, ...] = ()
    maybe: Inner | None = None
    derived: float = field(init=False, default=0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "derived", 2.0 * self.count)


def _message(exc_info) -> str:
    text = str(exc_info.value)
    assert "\n" not in text
    return text


def test_nested_tree_is_built_with_types_converted():
    obj = build(
        Outer,
        {
            "count": 3,
            "label": "y",
            "flag": True,
            "point": [1, 2.5],
            "ids": [4, 5, 6],
            "edges": [[1, 2], [2, 3]],
            "inner": {"gain": 3, "limit": 0.5},
            "items": [{"gain": 1}, {"mode": "b"}],
            "maybe": {"gain": 4.0},
        },
    )
    assert obj == Outer(
        count=3,
        label="y",
        flag=True,
        point=(1.0, 2.5),
        ids=(4, 5, 6),
        edges=((1, 2), (2, 3)),
        inner=Inner(gain=3.0, limit=0.5, mode="b"),
        items=(Inner(gain=1.0), Inner(mode="b")),
        maybe=Inner(gain=4.0),
    )
    assert isinstance(obj.point[0], float) and isinstance(obj.inner.gain, float)  # int accepted for float
    assert obj.derived == 6.0  # init=False: computed, never read


def test_missing_fields_keep_the_enclosing_default():
    """inner's default is Inner(gain=2, mode="b"): giving only limit keeps gain 2 and mode "b"."""
    obj = build(Outer, {"count": 1, "inner": {"limit": 1.0}})
    assert obj.inner == Inner(gain=2.0, limit=1.0, mode="b")
    # below a None default (maybe) and in tuples the class defaults apply
    obj = build(Outer, {"count": 1, "maybe": {}, "items": [{}]})
    assert obj.maybe == Inner() and obj.items == (Inner(),)


def test_null_for_optional_and_instances_pass_through():
    obj = build(Outer, {"count": 1, "maybe": None, "inner": Inner(gain=5.0)})
    assert obj.maybe is None and obj.inner == Inner(gain=5.0)


@pytest.mark.parametrize(
    "data, path, value, allowed",
    [
        ({"count": 1, "colour": "red"}, "colour", "'red'", "unknown field of Outer"),
        ({"count": 1, "inner": {"gian": 1}}, "inner.gian", "1", "unknown field of Inner; allowed: gain, limit, mode"),
        ({"count": 1, "items": [{}, {"x": 1}]}, "items[1].x", "1", "unknown field of Inner"),
        ({"count": 1, "inner": {"gain": True}}, "inner.gain", "True", "must be a finite number, not a boolean"),
        ({"count": 1, "inner": {"gain": "2"}}, "inner.gain", "'2'", "not text"),
        ({"count": 1, "inner": {"gain": float("nan")}}, "inner.gain", "nan", "must be a finite number"),
        ({"count": 1.0}, "count", "1.0", "must be an integer"),
        ({"count": True}, "count", "True", "must be an integer"),
        ({"count": 1, "flag": 1}, "flag", "1", "must be true or false"),
        ({"count": 1, "label": 5}, "label", "5", "must be a string"),
        ({"count": 1, "inner": {"mode": "c"}}, "inner.mode", "'c'", "must be one of 'a', 'b'"),
        ({"count": 1, "inner": {"limit": "big"}}, "inner.limit", "'big'", "must be a finite number or null"),
        ({"count": 1, "point": [1.0]}, "point", "[1.0]", "must be a list of 2 finite numbers (got 1)"),
        ({"count": 1, "point": 1.0}, "point", "1.0", "must be a list of 2 finite numbers"),
        ({"count": 1, "ids": [1, 2.5]}, "ids[1]", "2.5", "must be an integer"),
        ({"count": 1, "edges": [[1, 2, 3]]}, "edges[0]", "[1, 2, 3]", "must be a list of 2 integers"),
        ({"count": 1, "inner": 3}, "inner", "3", "must be a mapping of Inner fields (gain, limit, mode)"),
        ({"count": 1, "maybe": 3}, "maybe", "3", "or null"),
        ({"count": 1, "inner": {"gain": -1}}, "inner.gain", "-1", "must be >= 0"),
        ({"count": 1, "pair": {"lo": 2}}, "pair.lo", "2", "need lo < hi"),
    ],
)
def test_refusals_name_source_path_value_and_what_is_allowed(data, path, value, allowed):
    with pytest.raises(ConfigError) as exc_info:
        build(Outer, data, source="cfg.yaml")
    text = _message(exc_info)
    assert text.startswith(f"cfg.yaml: {path} = {value}: "), text
    assert allowed in text


def test_post_init_message_is_not_repeated():
    """Inner's own message starts 'inner gain = -1.0: '; build names the field itself and keeps the rest."""
    with pytest.raises(ConfigError) as exc_info:
        build(Outer, {"count": 1, "inner": {"gain": -1}}, source="cfg.yaml")
    assert _message(exc_info) == "cfg.yaml: inner.gain = -1: must be >= 0"


def test_post_init_error_subclass_is_kept():
    with pytest.raises(_Special, match=r"^cfg\.yaml: inner\.limit = -2: limit must be > 0"):
        build(Outer, {"count": 1, "inner": {"limit": -2}}, source="cfg.yaml")


def test_joint_refusal_names_the_mapping():
    """lo = 0.5, hi = 0.2: each alone is fine against the defaults (0, 1), so the whole mapping is named."""
    with pytest.raises(ConfigError) as exc_info:
        build(Outer, {"count": 1, "pair": {"lo": 0.5, "hi": 0.2}}, source="cfg.yaml")
    assert _message(exc_info).startswith("cfg.yaml: pair = {'lo': 0.5, 'hi': 0.2}: need lo < hi")


def test_missing_required_field_and_non_mapping_root():
    with pytest.raises(ConfigError, match=r"^cfg\.yaml: count is missing: required, an integer$"):
        build(Outer, {}, source="cfg.yaml")
    with pytest.raises(ConfigError, match=r"^cfg\.yaml: <root> = \[1\]: must be a mapping of Outer fields"):
        build(Outer, [1], source="cfg.yaml")
    with pytest.raises(ConfigError, match=r"^sub\.count is missing"):  # no source: no prefix
        build(Outer, {}, path="sub")


def test_not_a_dataclass_or_unsupported_annotation_is_a_type_error():
    @dataclass(frozen=True)
    class Odd:
        x: dict[str, int] = field(default_factory=dict)

    with pytest.raises(TypeError):
        build(dict, {})
    with pytest.raises(TypeError, match="unsupported annotation"):
        build(Odd, {"x": {}})


def test_to_plain_converts_tuples_and_arrays_and_round_trips():
    obj = build(Outer, {"count": 2, "point": [1, 2], "edges": [[1, 2]], "items": [{"gain": 3}], "maybe": {}})
    plain = to_plain(obj)
    assert plain["point"] == [1.0, 2.0] and plain["edges"] == [[1, 2]] and "derived" not in plain
    assert plain["inner"] == {"gain": 2.0, "limit": None, "mode": "b"}
    assert build(Outer, plain) == obj
    assert to_plain({"a": np.array([[1.0, 2.0]]), "b": np.float64(3.0), "c": np.int64(4)}) == {
        "a": [[1.0, 2.0]],
        "b": 3.0,
        "c": 4,
    }
    assert type(to_plain(np.int64(4))) is int
    with pytest.raises(TypeError):
        to_plain(object())


def test_controller_params_round_trip_and_overlay():
    """The whole controller tree: to_plain -> build gives an equal object; one gain changes only that gain."""
    default = ControllerParams()
    assert build(ControllerParams, to_plain(default)) == default
    changed = build(ControllerParams, {"position": {"k11": 0.25}})
    assert changed.position.k11 == 0.25
    assert changed.position == type(default.position)(**{**to_plain(default.position), "k11": 0.25})
    assert changed.velocity == default.velocity


def test_config_error_format():
    err = config_error("f.yaml", "a.b[2]", "x" * 500, "must be short\n(really)")
    text = str(err)
    assert isinstance(err, ConfigError) and "\n" not in text
    assert text.startswith("f.yaml: a.b[2] = 'xxx") and text.endswith("...: must be short (really)")


def test_leaf_paths_descend_into_nested_dataclasses():
    paths = [p for p, _ in leaf_paths(Outer)]
    assert paths[:6] == ["count", "label", "flag", "point", "ids", "edges"]
    assert "inner.gain" in paths and "items[].mode" in paths and "maybe.limit" in paths
    assert "derived" not in paths
