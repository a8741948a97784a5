"""Reading a scenario file (with its ``base:`` chain) into a :class:`~testbed.scenario.spec.Scenario`, and
writing one back as YAML.

:func:`load_scenario` = read YAML -> :func:`testbed.scenario.schema.build` (types, unknown keys, each
dataclass's own checks) -> :func:`testbed.scenario.validation.validate` (ranges and cross-field rules) ->
:meth:`Scenario.resolved` (default graph written out, limits pushed into the controller).  Every refusal is
one line, ``"<file>: <field path> = <value>: <what is allowed>"``.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from testbed.files.reading import MAX_SCENARIO_BYTES, parse_yaml, read_input_text
from testbed.files.writing import write_text_atomic
from testbed.scenario.schema import build, config_error, to_plain
from testbed.scenario.spec import Scenario
from testbed.scenario.validation import validate

__all__ = ["MAX_BASE_DEPTH", "SWEEP_FIELDS", "with_base", "load_scenario", "scenario_to_yaml", "dump_scenario"]

MAX_BASE_DEPTH = 8
"""Most ``base:`` files one scenario may stand on (a guard against a cycle)."""


def _merged(base: Any, over: Any) -> Any:
    """``over`` on top of ``base``: mappings merged key by key (recursively), anything else replaced."""
    if isinstance(base, Mapping) and isinstance(over, Mapping):
        out = dict(base)
        for key, value in over.items():
            out[key] = _merged(base[key], value) if key in base else value
        return out
    return over


SWEEP_FIELDS = ("seeds", "first_seed", "grid", "random", "set", "plant", "logs", "metrics")
"""Fields of a sweep file (``testbed.campaigns.sweep_file.SweepSpec``) that no scenario has: a ``base:`` whose file
has one of them names a sweep file, not a scenario."""


def _check_base_fields(base: Mapping[str, Any], path: str, ref: str, source: str) -> None:
    """A base file's own top-level fields must be a scenario's, and the refusal names the base file, not the file
    that stands on it (merged, the field would look like the child's)."""
    allowed = {f.name for f in dataclasses.fields(Scenario)} | {"base"}
    unknown = [str(k) for k in base if k not in allowed]
    if not unknown:
        return
    sweep = [k for k in unknown if k in SWEEP_FIELDS]
    if sweep:
        raise config_error(
            source,
            "base",
            ref,
            f"{path!r} is not a scenario file but a sweep file (it has {', '.join(sweep)}; docs/campaigns.md): "
            "base must name a scenario, e.g. the sweep's own base",
        )
    key = unknown[0]
    raise config_error(
        path,
        key,
        base[key],
        f"unknown field of Scenario (in the base file of {source}); allowed: {', '.join(sorted(allowed))}",
    )


def with_base(data: Mapping[str, Any], folder: Path, source: str, depth: int = 0) -> Mapping[str, Any]:
    """``data`` with its ``base:`` file (a path relative to ``folder``, the scenario's own folder) under it: the
    base scenario's mapping, its own base first, with ``data``'s keys merged on top (mappings key by key,
    lists and values replaced).  Without ``base`` the mapping itself."""
    if "base" not in data:
        return data
    ref = data["base"]
    if not isinstance(ref, str) or not ref.strip():
        raise config_error(source, "base", ref, "must be the path of a scenario file, relative to this one")
    if depth >= MAX_BASE_DEPTH:
        raise config_error(source, "base", ref, f"at most {MAX_BASE_DEPTH} base files deep (is there a cycle?)")
    path = folder / ref
    base = parse_yaml(read_input_text(path, "base scenario file", MAX_SCENARIO_BYTES), str(path))
    if not isinstance(base, Mapping):
        raise config_error(str(path), "", base, "a scenario file must hold one YAML mapping")
    _check_base_fields(base, str(path), ref, source)
    base = with_base(base, path.parent, str(path), depth + 1)
    return _merged(base, {k: v for k, v in data.items() if k != "base"})


def load_scenario(
    path_or_mapping: str | os.PathLike | Mapping[str, Any], source: str | None = None, folder: Path | None = None
) -> Scenario:
    """Read, build, validate and resolve a scenario.

    Args:
        path_or_mapping: a YAML file (str or path) or an already parsed mapping.
        source: name used in messages; default the file name as given, or ``<mapping>``.
        folder: where a mapping's ``base:`` path starts (a file's own folder; default the working folder).

    Returns:
        the :meth:`Scenario.resolved` scenario.

    Raises:
        ConfigError: a file that cannot be read or is too large (:func:`testbed.files.reading.read_input_text`),
            invalid YAML or beyond its limits (names the file, line and column,
            :func:`testbed.files.reading.parse_yaml`),
            a document that is not a mapping, or any refusal of :func:`testbed.scenario.schema.build` or
            :func:`validate` (one line).
        ScenarioAssumptionError: Assumption 2 or 3 fails (a ConfigError and an AssumptionError).
    """
    if isinstance(path_or_mapping, Mapping):
        data: Any = path_or_mapping
        source = source or "<mapping>"
        folder = folder if folder is not None else Path(".")
    else:
        source = source or str(path_or_mapping)
        data = parse_yaml(read_input_text(path_or_mapping, "scenario file", MAX_SCENARIO_BYTES), source)
        if not isinstance(data, Mapping):
            raise config_error(
                source, "", data, "a scenario file must hold one YAML mapping (name: ..., followers: ...)"
            )
        folder = Path(path_or_mapping).parent
    data = with_base(data, folder, source)
    scenario = build(Scenario, data, "", source)
    validate(scenario, source)
    return scenario.resolved()


def scenario_to_yaml(scenario: Scenario) -> str:
    """The :meth:`Scenario.resolved` scenario as YAML text, every field written out."""
    plain = to_plain(scenario.resolved())
    header = (
        "# Resolved scenario (testbed.scenario.spec.dump_scenario): every default written out.\n"
        "# Schema: docs/scenarios.md.  realism: null = the plant's default (JSBSim on, simplified off).\n"
    )
    return header + yaml.safe_dump(plain, sort_keys=False, default_flow_style=None, width=100, allow_unicode=True)


def dump_scenario(scenario: Scenario, path: str | os.PathLike) -> str:
    """Write :func:`scenario_to_yaml` to ``path``; ``load_scenario(path) == scenario.resolved()``.  Returns the text."""
    text = scenario_to_yaml(scenario)
    write_text_atomic(path, text)
    return text
