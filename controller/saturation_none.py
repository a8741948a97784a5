"""The input-channel interface shared by the saturation variants, and the variant ``none``.

Every variant (``none`` here, IDSBC in :mod:`controller.saturation_idsbc`, DSBC in
:mod:`controller.saturation_dsbc`, ASBC in :mod:`controller.saturation_asbc`) turns the input the
law asks for into the input the aircraft receives.  Each is written for ONE follower and one
channel (thrust with limits (T_min, T_max) [N], elevator with +-delta_max [rad]) as four
``@jit`` functions of scalars, a per-follower state (a NamedTuple of floats) and a parameter
record (a NamedTuple built by the parameter dataclass's ``record()``), with the same signatures
for every variant ``<kind>`` in {none, idsbc, dsbc, asbc}, so that the per-tick kernel can swap
them per channel:

* ``<kind>_start(initial_input, rec) -> state``: start from the input the aircraft flies now.
* ``<kind>_output(state, rec) -> float``: the applied input now.
* ``<kind>_compensation(state, rec) -> float``: the signal the next-outer law subtracts:
  zeta_i1 / zeta_i2 for IDSBC (the law's command is ``desired - zeta``, eqs. 25, 31), the
  auxiliary state zeta for ASBC (the law uses the compensated error ``e - zeta``), 0 for DSBC
  and ``none``.
* ``<kind>_step(state, desired, desired_rate, error, input_gain, dt, rec) -> state``: advance one
  control period dt [s]; ``<kind>_output`` of the new state is the input for the next period.

  - ``desired``: the input the law wants, before any saturation handling.  In the paper's
    velocity loop this is ``T_bar_i + zeta_i1 = g_iV^-1 nu`` (eq. 25), in the elevator loop
    ``delta_bar_ie + zeta_i2`` (eq. 31) [N or rad].
  - ``desired_rate``: an estimate of d desired / dt (a differentiator output) [N/s or rad/s];
    0.0 = no feed-forward.
  - ``error``, ``input_gain``: the tracking error e of the state the input drives (e_i2 [m/s]
    for thrust, e_i6 [rad/s] for the elevator) and the input gain g of that state (g_iV
    [1/kg], b [1/s^2]); 0.0 and 1.0 when there is none.  The dynamic systems use the
    cross term g e (eqs. 27, 35); ASBC uses them in its |e g Delta u| term.
  - ``dt`` is not checked per step (it is a hot path): the caller validates it once with
    :func:`check_dt`.

``none`` applies the desired input unlimited: the run of Fig. 10 ("the simulation without
considering the input saturation problem").  Its record holds the limits only to report where
the applied input leaves them (:func:`none_exceeds`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from controller.errors import ConfigError
from controller.jit import jit

__all__ = [
    "InputLimits",
    "InputLimitsRecord",
    "NoSaturationState",
    "check_dt",
    "clip_to_interval",
    "none_start",
    "none_output",
    "none_compensation",
    "none_step",
    "none_exceeds",
]


class InputLimitsRecord(NamedTuple):
    """The limits of one input channel as the kernels read them [input unit]."""

    lower: float  #: lower limit (T_min [N], -delta_max [rad])
    upper: float  #: upper limit (T_max [N], delta_max [rad])


@dataclass(frozen=True)
class InputLimits:
    """Magnitude limits of one input channel, common to all followers.

    Attributes:
        lower, upper: the input range [unit of the input: N for thrust, rad for the elevator];
            paper (0, 120) N and (-0.8, 0.8) rad (Section 4).
    """

    lower: float
    upper: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.lower) and np.isfinite(self.upper) and self.upper > self.lower):
            raise ConfigError(f"input limits need finite lower < upper, got ({self.lower}, {self.upper})")

    @property
    def symmetric(self) -> bool:
        """True for limits of the form (-u_max, u_max)."""
        return self.lower == -self.upper

    def clip(self, u: np.ndarray) -> np.ndarray:
        """sat(u): the hard saturation onto [lower, upper], shape of u."""
        return np.clip(np.asarray(u, dtype=float), self.lower, self.upper)

    def record(self) -> InputLimitsRecord:
        """The limits as a record for the ``none_*`` kernels."""
        return InputLimitsRecord(lower=float(self.lower), upper=float(self.upper))


class NoSaturationState(NamedTuple):
    """State of the variant ``none`` for one follower."""

    applied: float  #: the applied input (= the last desired input) [input unit]


def check_dt(dt: float) -> float:
    """dt as a float, > 0 and finite, else ConfigError (the callers' check of the step)."""
    if not (np.isfinite(dt) and dt > 0.0):
        raise ConfigError(f"dt = {dt!r}: must be finite and > 0")
    return float(dt)


@jit
def clip_to_interval(x: float, lower: float, upper: float) -> float:
    """np.clip(x, lower, upper) for one value: min(max(x, lower), upper); NaN stays NaN."""
    if x < lower:
        return lower
    if x > upper:
        return upper
    return x


@jit
def none_start(initial_input: float, rec: InputLimitsRecord) -> NoSaturationState:
    """Applied input = ``initial_input`` until the first step (any value; none does not limit)."""
    return NoSaturationState(float(initial_input))


@jit
def none_output(state: NoSaturationState, rec: InputLimitsRecord) -> float:
    """The applied input (= the last desired input) [input unit]."""
    return state.applied


@jit
def none_compensation(state: NoSaturationState, rec: InputLimitsRecord) -> float:
    """No compensation: 0."""
    return 0.0


@jit
def none_step(
    state: NoSaturationState,
    desired: float,
    desired_rate: float,
    error: float,
    input_gain: float,
    dt: float,
    rec: InputLimitsRecord,
) -> NoSaturationState:
    """Applied input = ``desired`` (the other arguments are accepted and unused)."""
    return NoSaturationState(float(desired))


@jit
def none_exceeds(state: NoSaturationState, rec: InputLimitsRecord) -> bool:
    """True where the applied input lies outside [lower, upper] (the report of Fig. 10)."""
    return state.applied < rec.lower or state.applied > rec.upper
