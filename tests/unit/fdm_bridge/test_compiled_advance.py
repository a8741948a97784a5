"""The generic compiled advance (fdm_bridge.plant.advance_period): the step record's type chooses the plant's own
kernel, compiled and as Python, so the closed loop names no plant.

Airframe from the XML, ISA atmosphere (conftest fixtures): no JSBSim."""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
import pytest

from controller.jit import JIT_ENABLED, jit_uncached
from fdm_bridge.options import PlantRates, RealismOptions
from fdm_bridge.plant import advance_period, register_compiled_advance
from fdm_bridge.simplified import SimplifiedPlant
from fdm_bridge.simplified_kernel import advance_period as simplified_advance
from tests.unit.fdm_bridge.test_simplified_kernel import STARTS


@jit_uncached
def _advance_twice(step, thrust, elevator, out):
    """A compiled caller of the generic advance, as the closed loop is (it imports no plant); the bank command
    (zeros) is not read by a 2-D plant."""
    bank = np.zeros(thrust.shape[0])
    advance_period(step, thrust, elevator, bank, out)
    advance_period(step, thrust, elevator, bank, out)


def test_the_generic_advance_flies_the_simplified_kernel(xml_airframe, isa_300m):
    """Through the generic advance, compiled and as Python, the plant flies bit for bit as through its own kernel."""
    rates = PlantRates(100.0, 200.0)
    realism = RealismOptions()
    plants = [SimplifiedPlant(4, 300.0, rates, realism, airframe=xml_airframe, environment=isa_300m) for _ in range(3)]
    starts = [p.reset(STARTS) for p in plants]
    outs = [np.empty((8, 4)) for _ in plants]
    thrust, elevator = starts[0].thrust_n + 20.0, starts[0].elevator_rad - 0.1
    bank = np.full(4, 0.3)  # ignored by the 2-D plant
    for _ in range(50):
        simplified_advance(plants[0].compiled_step(), thrust, elevator, bank, outs[0])
        simplified_advance(plants[0].compiled_step(), thrust, elevator, bank, outs[0])
        _advance_twice(plants[1].compiled_step(), thrust, elevator, outs[1])
        advance_period(plants[2].compiled_step(), thrust, elevator, bank, outs[2])  # as Python: dispatched per call
        advance_period(plants[2].compiled_step(), thrust, elevator, bank, outs[2])
    assert np.array_equal(outs[0], outs[1]) and np.array_equal(outs[0], outs[2])
    assert not np.array_equal(outs[0][:2], np.vstack([STARTS.x, STARTS.z]))  # it flew


class _CountingStep(NamedTuple):
    """A made-up plant's step record: its advance counts the periods into ``out``."""

    periods: np.ndarray


@numba.njit
def _count(step, thrust, elevator, bank, out):
    step.periods[0] += 1
    out[0, :] = step.periods[0] + thrust


def test_a_plant_registers_its_own_advance_by_its_record_type():
    register_compiled_advance(_CountingStep, _count)
    step, out = _CountingStep(np.zeros(1, np.int64)), np.zeros((8, 2))
    _advance_twice(step, np.full(2, 0.5), np.zeros(2), out)  # compiled for this record: _count, not the kernel
    assert step.periods[0] == 2 and np.all(out[0] == 2.5) and np.all(out[1:] == 0.0)
    with pytest.raises(ValueError, match="registered already"):
        register_compiled_advance(_CountingStep, _count)


class _Unregistered(NamedTuple):
    periods: np.ndarray


def test_a_record_no_plant_registered_is_refused():
    if JIT_ENABLED:
        with pytest.raises(numba.TypingError):
            _advance_twice(_Unregistered(np.zeros(1)), np.zeros(2), np.zeros(2), np.zeros((8, 2)))
    with pytest.raises(TypeError, match="no compiled advance is registered for a _Unregistered"):
        advance_period(_Unregistered(np.zeros(1)), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros((8, 2)))
