"""One JSBSim instance with checked, cached property access.

JSBSim silently *creates* a property when a misspelt name is written and
raises a bare ``KeyError`` when one is read; both become :class:`PropertyError`
here, naming the property and the aircraft.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import jsbsim

from aircraft import DEFAULT_AIRCRAFT, aircraft_root, available_aircraft
from fdm_bridge.errors import AircraftLoadError, PropertyError

jsbsim.FGJSBBase().debug_lvl = 0  # no banner or load chatter on stdout


@contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence JSBSim's C++ writes to stdout (it prints even at debug level 0)."""
    try:
        fd = os.dup(1)
    except OSError:  # no real stdout (e.g. some embedded interpreters)
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            try:
                yield
            finally:
                os.dup2(fd, 1)
    finally:
        os.close(fd)


class JSBSimSession:
    """A loaded aircraft in its own ``FGFDMExec``.

    Parameters
    ----------
    aircraft:
        Name of an aircraft folder under ``aircraft_root``.
    dt_s:
        FDM integration step [s].
    aircraft_root_dir:
        Folder of aircraft; default: the one shipped with the package.
    """

    def __init__(
        self, aircraft: str = DEFAULT_AIRCRAFT, dt_s: float | None = None, aircraft_root_dir: Path | str | None = None
    ) -> None:
        root = Path(aircraft_root_dir) if aircraft_root_dir is not None else aircraft_root()
        self.aircraft = aircraft
        xml = root / aircraft / f"{aircraft}.xml"
        if not xml.is_file():
            known = ", ".join(available_aircraft()) if aircraft_root_dir is None else "see that folder"
            raise AircraftLoadError(f"aircraft {aircraft!r}: no file {xml} (available: {known})")
        with _quiet_stdout():
            self.fdm = jsbsim.FGFDMExec(str(root), None)
            self.fdm.set_debug_level(0)
            self.fdm.set_aircraft_path(".")
            self.fdm.set_engine_path(".")
            self.fdm.set_systems_path(".")
            if dt_s is not None:
                # Before load_model: FCS components (servo, lag integrators) copy dt when built.
                self.fdm.set_dt(dt_s)
            try:
                ok = self.fdm.load_model(aircraft)
            except Exception as exc:  # JSBSim raises its own error types on bad XML
                raise AircraftLoadError(
                    f"aircraft {aircraft!r}: JSBSim failed to load {xml}: {str(exc).strip() or type(exc).__name__}"
                ) from exc
        if not ok:
            raise AircraftLoadError(f"aircraft {aircraft!r}: JSBSim failed to load {xml}")
        self._pm = self.fdm.get_property_manager()
        self._nodes: dict[str, object] = {}

    def node(self, name: str):
        """Cached property node; :class:`PropertyError` if the aircraft lacks it."""
        node = self._nodes.get(name)
        if node is None:
            try:
                known = self._pm.hasNode(name)
            except RuntimeError:  # JSBSim refuses characters outside [A-Za-z0-9._-/]
                known = False
            if not known:
                raise PropertyError(f"aircraft {self.aircraft!r} has no JSBSim property {name!r}")
            node = self._pm.get_node(name)
            self._nodes[name] = node
        return node

    def get(self, name: str) -> float:
        return self.node(name).get_double_value()

    def set(self, name: str, value: float) -> None:
        self.node(name).set_double_value(float(value))

    def run_ic(self) -> None:
        with _quiet_stdout():
            ok = self.fdm.run_ic()
        if not ok:
            raise AircraftLoadError(f"aircraft {self.aircraft!r}: JSBSim rejected the initial conditions")

    def run(self) -> bool:
        return self.fdm.run()
