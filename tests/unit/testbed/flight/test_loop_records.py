"""The closed loop's status codes (IntEnum classes, compiled in as constants) and its per-part helpers, which do
nothing for a part that is off."""

from __future__ import annotations

import numpy as np
import pytest

from fdm_bridge.plant import STATE_DTYPE
from testbed.flight.closed_loop import (
    Breach,
    EnvelopeRecord,
    envelope_breach,
    follower_breach,
    inside_envelope,
    plant_commands,
)

ENVELOPE = EnvelopeRecord(
    airspeed_min_mps=15.0,
    airspeed_max_mps=45.0,
    alpha_max_rad=0.3,
    gamma_max_rad=0.5,
    origin_altitude_m=300.0,
    altitude_min_m=50.0,
)


def _state(**fields) -> np.ndarray:
    s = np.zeros(2, STATE_DTYPE)
    s["V"] = 30.0
    for name, value in fields.items():
        s[name][1] = value
    return s


@pytest.mark.parametrize(
    ("fields", "breach", "words"),
    [
        ({}, Breach.INSIDE, None),
        ({"q": np.nan}, Breach.NOT_FINITE, "follower 2: the state is not finite"),
        ({"V": 10.0}, Breach.SLOW, "follower 2: airspeed below 15 m/s"),
        ({"V": 50.0}, Breach.FAST, "follower 2: airspeed above 45 m/s"),
        ({"alpha": -0.4}, Breach.STALL, "follower 2: angle of attack beyond +-0.3 rad"),
        ({"gamma": 0.6}, Breach.STEEP, "follower 2: flight-path angle beyond +-0.5 rad"),
        ({"z": -260.0}, Breach.LOW, "follower 2: height below 50 m"),
        ({"V": 10.0, "alpha": 0.4}, Breach.SLOW, "airspeed below"),  # the first limit in Breach's order
    ],
)
def test_each_breach_is_its_enum_member_and_its_words(fields, breach, words):
    state = _state(**fields)
    code = follower_breach(state[1], ENVELOPE)
    assert isinstance(code, Breach) and code is breach  # compiled too: numba hands back the member
    assert follower_breach(state[0], ENVELOPE) is Breach.INSIDE
    assert inside_envelope(state, ENVELOPE) == (breach is Breach.INSIDE)
    reason = envelope_breach(state, ENVELOPE)
    assert (reason is None) if words is None else (words in reason)


def test_the_plant_holds_the_controllers_commands_without_faults():
    from typing import NamedTuple

    class Buffers(NamedTuple):  # plant_commands reads only the diagnostics of the controller's buffers
        diagnostics: np.ndarray

    fields = ("thrust_cmd_n", "elevator_cmd_rad", "bank_cmd_rad")
    diagnostics = np.zeros(3, [(name, np.float64) for name in fields])
    diagnostics["thrust_cmd_n"], diagnostics["elevator_cmd_rad"] = [1.0, 2.0, 3.0], [-0.1, -0.2, -0.3]
    diagnostics["bank_cmd_rad"] = [0.1, 0.0, -0.2]
    thrust, elevator, bank = plant_commands(Buffers(diagnostics), None)
    assert thrust.tolist() == [1.0, 2.0, 3.0] and elevator.tolist() == [-0.1, -0.2, -0.3]
    assert bank.tolist() == [0.1, 0.0, -0.2]
