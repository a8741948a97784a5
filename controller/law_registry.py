"""The registries of position laws and saturation channels: what a scenario may name, and what each name is.

A **position law** turns a follower's own state, its own estimate of the leader and what its in-neighbours
send into the speed and flight-path commands (V_bar, gamma_bar) the inner loops track (step 1 of
:func:`controller.formation_controller.controller_tick`).  Two kinds register here:

* the laws compiled into the controller's kernel (the paper's (23), plain backstepping, APF), each registered
  by its own module with the code the kernel dispatches on;
* a **per-tick law**: a Python function of arrays (:class:`LawInputs` in, :class:`LawCommand` out), called once
  per control tick for every follower at once, then the same kernel clips its commands, runs the observer and
  the inner loops.  A new law is one module that calls :func:`register_position_law` (in-tree), or a package
  that names that module under the entry-point group ``formation_testbed.position_laws`` (out of tree);
  ``examples/consensus_law.py`` is one.

A per-tick law is distributed as the kernel is: row i of its output may depend only on row i of
:attr:`LawInputs.own` and on the rows of follower i's in-neighbours (:attr:`LawInputs.neighbour_index`).

A **saturation channel** is how the desired thrust or elevator is kept inside its limits (the paper's IDSBC,
DSBC, ASBC, none); :mod:`controller.input_channel` registers them with their kernel codes.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from controller.errors import ConfigError

__all__ = [
    "ENTRY_POINT_GROUP",
    "EXTERNAL_LAW",
    "COMPILED_LAW_FIELDS",
    "LawInputs",
    "LawCommand",
    "PositionLawSpec",
    "register_position_law",
    "unregister_position_law",
    "position_law",
    "position_law_names",
    "ChannelSpec",
    "register_channel",
    "channel",
    "channel_names",
]

ENTRY_POINT_GROUP = "formation_testbed.position_laws"
"""Entry-point group of out-of-tree position laws: each entry point names a module that registers its law."""
LAWS_VARIABLE = "FORMATION_LAWS"
"""Environment variable: comma-separated modules or .py files of position laws to register (inherited by a
sweep's worker processes)."""
EXTERNAL_LAW = -1
"""The kernel's code for a per-tick law: the commands are supplied before the tick."""
COMPILED_LAW_FIELDS = (
    *("p_dot_des_x", "p_dot_des_z", "u_x", "u_z", "u_raw_x", "u_raw_z", "speed_limited"),
    *("l", "l_bound", "inside_envelope", "eps", "rho", "l1", "f_ie", "S_x", "S_z", "mu_det", "lyapunov", "varpi"),
)
"""What the compiled position laws compute and log (the paper's terms of Section 3.1 among them, docs/log-format.md):
a per-tick law's log has its own columns instead."""


@dataclass(frozen=True)
class LawInputs:
    """What a per-tick position law reads at time t, for n followers and E in-edges (SI, the paper's frame).

    Row i of each (n, ...) array is follower i's own: what it measures of itself, its own estimate of the
    leader (from the distributed observer), its slot.  ``neighbour_index`` and ``neighbour_offsets`` are the
    graph's in-edges in CSR order: follower i hears followers ``neighbour_index[neighbour_offsets[i]:
    neighbour_offsets[i + 1]]`` (0-based), whose positions and slots are the rows of ``neighbour_position_m``
    and ``neighbour_slot_m`` at the same edge indices.
    """

    t_s: float
    position_m: np.ndarray  #: (n, 2) x, z [m]
    velocity_mps: np.ndarray  #: (n, 2) inertial velocity V (cos gamma, sin gamma) [m/s]
    airspeed_mps: np.ndarray  #: (n,) V [m/s]
    flight_path_rad: np.ndarray  #: (n,) gamma [rad]
    leader_position_m: np.ndarray  #: (n, 2) each follower's estimate of the leader's position [m]
    leader_velocity_mps: np.ndarray  #: (n, 2) ... of its velocity [m/s]
    slot_m: np.ndarray  #: (n, 2) each follower's slot offset p_bar_id, leader-fixed [m]
    neighbour_offsets: np.ndarray  #: (n + 1,) int64, CSR row offsets of the in-edges
    neighbour_index: np.ndarray  #: (E,) int64, the sender of each in-edge, 0-based
    neighbour_position_m: np.ndarray  #: (E, 2) the sender's position as it sends it [m]
    neighbour_slot_m: np.ndarray  #: (E, 2) the sender's slot offset [m]
    dt_s: float  #: the control period [s]

    @property
    def n(self) -> int:
        return int(self.position_m.shape[0])


@dataclass(frozen=True)
class LawCommand:
    """A per-tick law's output for every follower: V_bar [m/s] and gamma_bar [rad], (n,) each, before the
    controller's command limits (which clip them as they clip the compiled laws'); ``columns``: the values of
    the law's own log columns (:attr:`PositionLawSpec.columns`), name -> (n,)."""

    speed_mps: np.ndarray
    flight_path_rad: np.ndarray
    columns: Mapping[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class PositionLawSpec:
    """One registered position law.

    Attributes:
        name: what ``controller.position_law`` names it.
        description: one line for ``--help`` texts and docs.
        code: the kernel's dispatch code of a compiled law, or :data:`EXTERNAL_LAW` for a per-tick law.
        params_field: the :class:`~controller.formation_controller.ControllerParams` field holding a compiled
            law's gains (``position``, ``backstepping``, ``apf``); None for a per-tick law.
        gain_field: that law's linear gain (``k11``, ``k1``, ``k_att``): the derived defaults' speed cap and
            transit time rest on it.
        paper_regions: it is the paper's law: it holds the collision-avoidance regions, so the path timing may
            fly it synchronised (``path_timing.mode: auto``).
        command: a per-tick law's function ``command(inputs, params) -> LawCommand``; None for a compiled law.
        params_type: a per-tick law's parameters dataclass, built from ``controller.law_params``.
        columns: (name, meaning with its unit) of each column a per-tick law logs, in the log after the columns
            every law has (a compiled law logs :data:`COMPILED_LAW_FIELDS` instead).
    """

    name: str
    description: str
    code: int = EXTERNAL_LAW
    params_field: str | None = None
    gain_field: str | None = None
    paper_regions: bool = False
    command: Callable[[LawInputs, Any], LawCommand] | None = None
    params_type: type | None = None
    columns: tuple[tuple[str, str], ...] = ()

    @property
    def compiled(self) -> bool:
        return self.code != EXTERNAL_LAW

    @property
    def log_columns(self) -> tuple[str, ...]:
        """The names of the columns this law logs of its own."""
        return COMPILED_LAW_FIELDS if self.compiled else tuple(name for name, _ in self.columns)

    def __post_init__(self) -> None:
        if self.compiled == (self.command is not None):
            raise ConfigError(f"position law {self.name!r}: give a kernel code or a per-tick command, not both")
        if self.compiled and self.columns:
            raise ConfigError(f"position law {self.name!r}: a compiled law logs COMPILED_LAW_FIELDS")


_LAWS: dict[str, PositionLawSpec] = {}
_ENTRY_POINTS_LOADED = False


def register_position_law(spec: PositionLawSpec) -> PositionLawSpec:
    """Register ``spec`` under its name (a second registration of the same name must be the same law)."""
    known = _LAWS.get(spec.name)
    same_module = _source(known) == _source(spec) and known.description == spec.description if known else False
    if known is not None and known != spec and not same_module:
        raise ConfigError(f"position law {spec.name!r} is registered already ({known.description})")
    _LAWS[spec.name] = spec
    return spec


def _source(spec: PositionLawSpec) -> tuple[str, str] | None:
    """Where a per-tick law's command is defined (file, qualified name): one module imported twice, by name and
    by its file in ``FORMATION_LAWS``, registers the same law twice."""
    code = getattr(spec.command, "__code__", None)
    return None if code is None else (code.co_filename, getattr(spec.command, "__qualname__", ""))


def unregister_position_law(name: str) -> None:
    """Remove a registered law (tests that register a law of their own)."""
    _LAWS.pop(name, None)


def _load_module(name: str) -> None:
    """Import ``name`` (a module name, or the path of a .py file) so that it registers its law."""
    path = Path(name)
    if name.endswith(".py"):
        spec = importlib.util.spec_from_file_location(f"formation_law_{path.stem}", path)
        if spec is None or spec.loader is None or not path.is_file():
            raise ConfigError(f"{LAWS_VARIABLE} = {name!r}: no such Python file")
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
    else:
        importlib.import_module(name)


def _load_entry_points() -> None:
    """Import every law module named by an entry point of :data:`ENTRY_POINT_GROUP` or in ``FORMATION_LAWS``."""
    global _ENTRY_POINTS_LOADED
    if _ENTRY_POINTS_LOADED:
        return
    _ENTRY_POINTS_LOADED = True
    for entry in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        entry.load()  # the module registers its law on import
    for name in filter(None, (part.strip() for part in os.environ.get(LAWS_VARIABLE, "").split(","))):
        _load_module(name)


def position_law_names() -> tuple[str, ...]:
    """Every registered law's name, the built-in ones first, then in registration order."""
    _load_entry_points()
    return tuple(_LAWS)


def position_law(name: str) -> PositionLawSpec:
    """The registered law ``name``; a one-line ConfigError naming the registered ones otherwise."""
    if name not in _LAWS:
        _load_entry_points()
    if name not in _LAWS:
        raise ConfigError(
            f"position_law = {name!r}: must be one of {', '.join(position_law_names())} (a law of your own "
            f"registers itself, or is named in {LAWS_VARIABLE}: docs/extending.md)"
        )
    return _LAWS[name]


@dataclass(frozen=True)
class ChannelSpec:
    """One registered saturation channel: its kernel code, and whether it handles asymmetric limits (the thrust
    channel's (0, 120) N)."""

    name: str
    description: str
    code: int
    asymmetric: bool = True


_CHANNELS: dict[str, ChannelSpec] = {}


def register_channel(spec: ChannelSpec) -> ChannelSpec:
    known = _CHANNELS.get(spec.name)
    if known is not None and known != spec:
        raise ConfigError(f"saturation channel {spec.name!r} is registered already")
    _CHANNELS[spec.name] = spec
    return spec


def channel_names(asymmetric: bool = False) -> tuple[str, ...]:
    """The registered channels' names (``asymmetric``: only those that handle asymmetric limits)."""
    return tuple(name for name, c in _CHANNELS.items() if c.asymmetric or not asymmetric)


def channel(name: str, field: str, asymmetric: bool = False) -> ChannelSpec:
    """The registered channel ``name`` for the scenario field ``field``; one ConfigError line otherwise."""
    allowed = channel_names(asymmetric)
    if name not in allowed:
        extra = " (dsbc handles symmetric limits only)" if asymmetric and name in _CHANNELS else ""
        raise ConfigError(f"{field} = {name!r}: must be {', '.join(allowed[:-1])} or {allowed[-1]}{extra}")
    return _CHANNELS[name]
