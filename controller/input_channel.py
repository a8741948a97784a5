"""The input channel: which saturation handling turns the input a law wants into the input flown.

A scenario picks one kind per input (``ControllerParams.thrust_saturation``,
``.elevator_saturation``): the paper's IDSBC (:mod:`controller.saturation_idsbc`), ref. [27]'s
DSBC (:mod:`controller.saturation_dsbc`), the auxiliary system of refs. [24, 25]
(:mod:`controller.saturation_asbc`) or none (:mod:`controller.saturation_none`).  Each kind has the
same four per-follower functions (start, output, compensation, step); this module selects among
them by the kind code in the channel's record, so that the controller's kernel has one code path
for every variant.  One record per follower and channel (:data:`CHANNEL_DTYPE`) holds the state
of every kind side by side; only the selected kind's fields move.

How the outer law uses the channel (:class:`ChannelRecord` flags):

* IDSBC: the law asks for ``u_d`` held inside the limits (``holds_feasible``; beyond its limit an
  input cannot be tracked and asking for it winds the dynamic system up, docs/controller.md,
  "Feasible input commands"); its command is ``u_d - zeta`` (``subtracts_compensation``, eqs. 25, 31).
* ASBC: the law's error is compensated, ``e - zeta`` (``compensates_error``).
* DSBC, none: ``u_d`` unchanged.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from controller.jit import jit
from controller.law_registry import ChannelSpec, channel, register_channel
from controller.saturation import ElevatorDynamicsParams, IdsbcRecord, IdsbcState, ThrustDynamicsParams
from controller.saturation_asbc import (
    AsbcParams,
    AsbcRecord,
    AsbcState,
    asbc_compensation,
    asbc_output,
    asbc_start,
    asbc_step,
)
from controller.saturation_dsbc import (
    DsbcParams,
    DsbcRecord,
    DsbcState,
    dsbc_compensation,
    dsbc_output,
    dsbc_start,
    dsbc_step,
)
from controller.saturation_idsbc import idsbc_compensation, idsbc_output, idsbc_start, idsbc_step
from controller.saturation_none import (
    InputLimits,
    InputLimitsRecord,
    NoSaturationState,
    none_compensation,
    none_output,
    none_start,
    none_step,
)

__all__ = [
    "IDSBC",
    "DSBC",
    "ASBC",
    "NONE",
    "CHANNEL_DTYPE",
    "ChannelRecord",
    "channel_record",
    "channel_start",
    "channel_output",
    "channel_compensation",
    "channel_step",
]

IDSBC, DSBC, ASBC, NONE = 0, 1, 2, 3
for _spec in (
    ChannelSpec("idsbc", "the paper's improved dynamic system (26)-(28), (34)-(36)", IDSBC),
    ChannelSpec("dsbc", "ref. [27]'s dynamic system (symmetric limits only)", DSBC, asymmetric=False),
    ChannelSpec("asbc", "the auxiliary system of refs. [24, 25]", ASBC),
    ChannelSpec("none", "no saturation handling: the desired input, clipped by the actuator", NONE),
):
    register_channel(_spec)

CHANNEL_DTYPE = np.dtype(
    [(f"idsbc_{name}", np.float64) for name in IdsbcState._fields]
    + [(f"dsbc_{name}", np.float64) for name in DsbcState._fields]
    + [(f"asbc_{name}", np.float64) for name in AsbcState._fields]
    + [(f"none_{name}", np.float64) for name in NoSaturationState._fields]
)
"""One follower's channel state: each kind's state fields, prefixed by the kind."""


class ChannelRecord(NamedTuple):
    """One input channel as the kernel reads it: the kind and every kind's record."""

    kind: int  #: IDSBC, DSBC, ASBC or NONE
    holds_feasible: bool  #: the law's desired input is held inside the limits first
    subtracts_compensation: bool  #: the law's command is desired - compensation
    compensates_error: bool  #: the law's error is e - compensation
    idsbc: IdsbcRecord
    dsbc: DsbcRecord
    asbc: AsbcRecord
    none: InputLimitsRecord


def channel_record(
    kind: str, dynamics: ThrustDynamicsParams | ElevatorDynamicsParams, dsbc: DsbcParams, asbc: AsbcParams
) -> ChannelRecord:
    """The record of one channel: ``kind`` ("idsbc", "dsbc", "asbc", "none") with the channel's
    limits from ``dynamics`` (the IDSBC parameters of that input)."""
    code = channel(kind, "saturation handling").code
    idsbc = dynamics.record()
    limits = InputLimits(idsbc.lower, idsbc.upper)
    if kind == "dsbc":
        dsbc_rec = dsbc.record(limits)  # refuses asymmetric limits with a ConfigError
    else:  # unused: a record of the right type, for symmetric stand-in limits
        dsbc_rec = dsbc.record(InputLimits(-abs(idsbc.upper), abs(idsbc.upper)))
    return ChannelRecord(
        kind=code,
        holds_feasible=kind == "idsbc",
        subtracts_compensation=kind == "idsbc",
        compensates_error=kind == "asbc",
        idsbc=idsbc,
        dsbc=dsbc_rec,
        asbc=asbc.record(limits),
        none=limits.record(),
    )


@jit
def _idsbc(c) -> IdsbcState:
    return IdsbcState(c["idsbc_intermediate"], c["idsbc_zeta"], c["idsbc_chi_hat"])


@jit
def _dsbc(c) -> DsbcState:
    return DsbcState(c["dsbc_intermediate"])


@jit
def _asbc(c) -> AsbcState:
    return AsbcState(c["asbc_applied"], c["asbc_zeta"], c["asbc_delta_u"])


@jit
def _none(c) -> NoSaturationState:
    return NoSaturationState(c["none_applied"])


@jit
def _store_idsbc(c, s: IdsbcState) -> None:
    c["idsbc_intermediate"] = s.intermediate
    c["idsbc_zeta"] = s.zeta
    c["idsbc_chi_hat"] = s.chi_hat


@jit
def _store_dsbc(c, s: DsbcState) -> None:
    c["dsbc_intermediate"] = s.intermediate


@jit
def _store_asbc(c, s: AsbcState) -> None:
    c["asbc_applied"] = s.applied
    c["asbc_zeta"] = s.zeta
    c["asbc_delta_u"] = s.delta_u


@jit
def _store_none(c, s: NoSaturationState) -> None:
    c["none_applied"] = s.applied


@jit
def channel_start(c, initial_input: float, rec: ChannelRecord) -> None:
    """Start the channel record ``c`` (CHANNEL_DTYPE) from the input flown now."""
    if rec.kind == IDSBC:
        _store_idsbc(c, idsbc_start(initial_input, rec.idsbc))
    elif rec.kind == DSBC:
        _store_dsbc(c, dsbc_start(initial_input, rec.dsbc))
    elif rec.kind == ASBC:
        _store_asbc(c, asbc_start(initial_input, rec.asbc))
    else:
        _store_none(c, none_start(initial_input, rec.none))


@jit
def channel_output(c, rec: ChannelRecord) -> float:
    """The input applied now [N or rad]."""
    if rec.kind == IDSBC:
        return idsbc_output(_idsbc(c), rec.idsbc)
    if rec.kind == DSBC:
        return dsbc_output(_dsbc(c), rec.dsbc)
    if rec.kind == ASBC:
        return asbc_output(_asbc(c), rec.asbc)
    return none_output(_none(c), rec.none)


@jit
def channel_compensation(c, rec: ChannelRecord) -> float:
    """What the outer law subtracts (zeta of IDSBC or ASBC; 0 for DSBC and none)."""
    if rec.kind == IDSBC:
        return idsbc_compensation(_idsbc(c), rec.idsbc)
    if rec.kind == DSBC:
        return dsbc_compensation(_dsbc(c), rec.dsbc)
    if rec.kind == ASBC:
        return asbc_compensation(_asbc(c), rec.asbc)
    return none_compensation(_none(c), rec.none)


@jit
def channel_step(
    c, desired: float, desired_rate: float, error: float, input_gain: float, dt: float, rec: ChannelRecord
) -> None:
    """Advance ``c`` one control period dt [s] towards the desired input (its rate, and the
    tracking error and input gain of the state the input drives: e_i2 and g_iV for thrust,
    e_i6 and b for the elevator)."""
    if rec.kind == IDSBC:
        _store_idsbc(c, idsbc_step(_idsbc(c), desired, desired_rate, error, input_gain, dt, rec.idsbc))
    elif rec.kind == DSBC:
        _store_dsbc(c, dsbc_step(_dsbc(c), desired, desired_rate, error, input_gain, dt, rec.dsbc))
    elif rec.kind == ASBC:
        _store_asbc(c, asbc_step(_asbc(c), desired, desired_rate, error, input_gain, dt, rec.asbc))
    else:
        _store_none(c, none_step(_none(c), desired, desired_rate, error, input_gain, dt, rec.none))
