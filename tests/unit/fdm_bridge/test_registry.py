"""The plant registry: the registered names, the refusal of an unknown one, and a plant added from outside."""

from __future__ import annotations

from pathlib import Path

import pytest

from controller.errors import ConfigError
from fdm_bridge import (
    SimplifiedPlant,
    make_plant,
    plant_entry,
    plant_names,
    register_plant,
    trim,
    trim_jsbsim,
    trim_simplified,
)
from fdm_bridge.jsbsim_workers import make_jsbsim_plant
from fdm_bridge.options import RealismOptions
from fdm_bridge.registry import unregister_plant
from fdm_bridge.simplified import make_simplified_plant
from testbed.campaigns.sweep_file import load_sweep
from testbed.cli.main import build_parser
from testbed.flight.run import run_scenario

#: The plants there are, in the order they register (a new plant adds its name here).
KNOWN = ("simplified", "jsbsim")
NAMES = ", ".join(KNOWN)
PAPER = (Path(__file__).resolve().parents[3] / "scenarios" / "paper_diamond.yaml").as_posix()


def test_the_registered_plants_are_the_two_plants():
    assert plant_names() == KNOWN  # this order: the tables that fly "both"
    simplified, jsbsim = plant_entry("simplified"), plant_entry("jsbsim")
    assert (simplified.factory, simplified.trim) == (make_simplified_plant, trim_simplified)
    assert (jsbsim.factory, jsbsim.trim) == (make_jsbsim_plant, trim_jsbsim)
    assert simplified.realism == RealismOptions.off() and jsbsim.realism == RealismOptions()
    plant = make_plant("simplified", 2)
    assert isinstance(plant, SimplifiedPlant) and plant.realism == RealismOptions.off()


@pytest.mark.parametrize("name", ["xplane", "both", "", "JSBSim", None])
def test_an_unknown_plant_is_refused_naming_the_registered_ones(name):
    message = f"plant = {name!r}: must be one of {NAMES}"
    for refuse in (lambda: make_plant(name, 2), lambda: trim(name, 30.0), lambda: run_scenario(PAPER, name)):
        with pytest.raises(ConfigError) as info:
            refuse()
        assert str(info.value) == message


def test_a_sweep_of_an_unknown_plant_is_refused(tmp_path):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"name: t\nbase: {PAPER}\nplant: xplane\n")
    with pytest.raises(ConfigError, match=rf"plant = 'xplane': must be one of {NAMES}$"):
        load_sweep(sweep)


def test_the_command_line_offers_the_registered_plants_and_both(capsys):
    parser = build_parser()
    assert parser.parse_args(["trim", "--plant", "simplified"]).plant == "simplified"
    with pytest.raises(SystemExit):
        parser.parse_args(["trim", "--plant", "both"])  # "both" only where several plants are flown
    assert f"invalid choice: 'both' (choose from {', '.join(map(repr, KNOWN))})" in capsys.readouterr().err
    assert parser.parse_args(["suite", "--plant", "both"]).plant == "both"


@pytest.fixture
def dummy_plant():
    """A plant "dummy" (the simplified model under another name), registered for one test and then removed."""
    register_plant("dummy", make_simplified_plant, trim=trim_simplified, realism=RealismOptions.off())
    try:
        yield "dummy"
    finally:
        unregister_plant("dummy")
    assert "dummy" not in plant_names()


def test_a_plant_registered_from_outside_is_offered_everywhere(dummy_plant, tmp_path, capsys):
    from testbed.cli.main import _plants

    assert plant_names() == (*KNOWN, dummy_plant)
    assert isinstance(make_plant(dummy_plant, 1), SimplifiedPlant)
    assert trim(dummy_plant, 30.0) == trim("simplified", 30.0)
    parser = build_parser()
    assert parser.parse_args(["run", PAPER, "--plant", dummy_plant]).plant == dummy_plant
    assert _plants("both") == (*KNOWN, dummy_plant)
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"name: t\nbase: {PAPER}\nplant: {dummy_plant}\ngrid:\n  plant: [jsbsim, {dummy_plant}]\n")
    assert load_sweep(sweep).spec.plant == dummy_plant
    with pytest.raises(ConfigError, match=rf"plant = 'xplane': must be one of {NAMES}, dummy$"):
        make_plant("xplane", 1)


def test_a_name_is_registered_once_and_never_as_both():
    with pytest.raises(ValueError, match="registered already"):
        register_plant("jsbsim", make_simplified_plant, trim=trim_simplified, realism=RealismOptions.off())
    for bad in ("both", "Bad Name", ""):
        with pytest.raises(ValueError, match="plant name"):
            register_plant(bad, make_simplified_plant, trim=trim_simplified, realism=RealismOptions.off())
    assert plant_names() == KNOWN
