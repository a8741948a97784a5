"""controller.law_registry: the registered position laws and channels, and a per-tick law's distributed inputs."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from controller.errors import ConfigError
from controller.formation_controller import ControllerParams
from controller.law_registry import (
    EXTERNAL_LAW,
    LawCommand,
    LawInputs,
    PositionLawSpec,
    channel_names,
    position_law,
    position_law_names,
    register_position_law,
    unregister_position_law,
)


def test_the_compiled_laws_are_registered_with_their_kernel_codes():
    assert position_law_names()[:3] == ("paper", "backstepping", "apf")
    assert [position_law(n).code for n in ("paper", "backstepping", "apf")] == [0, 1, 2]
    assert position_law("paper").paper_regions and not position_law("apf").paper_regions
    assert channel_names() == ("idsbc", "dsbc", "asbc", "none")
    assert channel_names(asymmetric=True) == ("idsbc", "asbc", "none")


def test_an_unknown_law_or_channel_is_one_line_naming_the_registered_ones():
    with pytest.raises(ConfigError, match=r"^position_law = 'pid': must be one of paper, backstepping, apf"):
        ControllerParams(position_law="pid")
    with pytest.raises(ConfigError, match=r"thrust_saturation = 'dsbc': must be idsbc, asbc or none"):
        ControllerParams(thrust_saturation="dsbc")


def test_a_registered_per_tick_law_is_accepted_and_runs_as_external():
    def hold(inputs: LawInputs, params) -> LawCommand:
        return LawCommand(inputs.airspeed_mps, inputs.flight_path_rad)

    register_position_law(PositionLawSpec("hold_test", "holds speed and angle", command=hold))
    try:
        assert "hold_test" in position_law_names()
        assert ControllerParams(position_law="hold_test").record(0.01).position_law == EXTERNAL_LAW
        with pytest.raises(ConfigError, match="registered already"):
            register_position_law(PositionLawSpec("hold_test", "another", command=hold))
    finally:
        unregister_position_law("hold_test")
    assert "hold_test" not in position_law_names()


def _inputs(rng: np.random.Generator) -> LawInputs:
    """Four followers on the chain 1 -> 2 -> 3, and 4 hearing 3 (CSR by receiver, senders 0-based)."""
    n = 4
    offsets = np.array([0, 0, 1, 2, 3])
    senders = np.array([0, 1, 2])
    position = rng.normal(0.0, 10.0, (n, 2))
    slots = rng.normal(0.0, 5.0, (n, 2))
    return LawInputs(
        t_s=1.0,
        position_m=position,
        velocity_mps=np.tile([30.0, 0.0], (n, 1)),
        airspeed_mps=np.full(n, 30.0),
        flight_path_rad=np.zeros(n),
        leader_position_m=rng.normal(0.0, 1.0, (n, 2)),
        leader_velocity_mps=np.tile([30.0, 0.1], (n, 1)),
        slot_m=slots,
        neighbour_offsets=offsets,
        neighbour_index=senders,
        neighbour_position_m=position[senders],
        neighbour_slot_m=slots[senders],
        dt_s=0.01,
    )


def test_the_consensus_example_is_the_printed_formula_and_reads_only_its_neighbours():
    law = importlib.import_module("examples.consensus_law")
    params = law.ConsensusParams(k_leader=0.3, k_consensus=0.2, max_relative_speed=1e9)  # bound off
    inputs = _inputs(np.random.default_rng(3))
    got = law.consensus_command(inputs, params)
    for i in range(inputs.n):  # the formula, one follower at a time
        e = inputs.position_m[i] - inputs.leader_position_m[i] - inputs.slot_m[i]
        s = np.zeros(2)
        for k in range(inputs.neighbour_offsets[i], inputs.neighbour_offsets[i + 1]):
            j = inputs.neighbour_index[k]
            s += (inputs.position_m[i] - inputs.slot_m[i]) - (inputs.position_m[j] - inputs.slot_m[j])
        v = inputs.leader_velocity_mps[i] - 0.3 * e - 0.2 * s
        assert got.speed_mps[i] == pytest.approx(np.hypot(*v), rel=1e-12)
        assert got.flight_path_rad[i] == pytest.approx(np.arctan2(v[1], v[0]), abs=1e-12)
    # follower 4 (index 3) reaches nobody: moving it changes no other follower's command
    moved = _inputs(np.random.default_rng(3))
    moved.position_m[3] += 50.0
    again = law.consensus_command(moved, params)
    np.testing.assert_array_equal(again.speed_mps[:3], got.speed_mps[:3])
    np.testing.assert_array_equal(again.flight_path_rad[:3], got.flight_path_rad[:3])


def test_one_law_module_imported_by_name_and_by_file_registers_once():
    from pathlib import Path

    from controller.law_registry import _load_module

    importlib.import_module("examples.consensus_law")
    path = Path(__file__).resolve().parents[3] / "examples" / "consensus_law.py"
    _load_module(str(path))  # as FORMATION_LAWS would: the same file as another module
    assert position_law("consensus").command.__code__.co_filename == str(path)
