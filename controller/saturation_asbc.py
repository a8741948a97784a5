"""ASBC: hard saturation with an auxiliary compensation system (the paper's refs. [24, 25], [28]).

The paper's reference list is not in our text, so the sources of its ASBC cannot be confirmed.
We implement the "auxiliary design system" of M. Chen, S. S. Ge, B. Ren, "Adaptive tracking
control of uncertain MIMO nonlinear systems with input constraints", Automatica 47(3),
452-465, 2011 -- the widely used compensation system the paper describes for [28] and
criticises in Remark 4 for [24-26, 28] -- written per follower (scalar input):

    u        = sat(v)                  the applied input: v hard-saturated onto [lower, upper]
    Delta u  = sat(v) - v
    zeta_dot = -k zeta - (|e g Delta u| + 0.5 (g Delta u)^2) / zeta^2 * zeta + g Delta u,   |zeta| >= sigma
    zeta_dot = 0,                                                                           |zeta| <  sigma

with v the desired input (``desired``), e the tracking error of the state the input drives
(``error``: e_i2 for thrust, e_i6 for the elevator), g that state's input gain
(``input_gain``; g = 1 gives exactly the scalar form of Chen, Ge, Ren as we were given it),
k > 1/2 and sigma > 0 small.  The gain g is our addition, so that zeta carries the unit of e.
Only abstract pages were reachable from here: the form is **unverified against the full text,
and we give no equation number**.

How zeta is used: :func:`asbc_compensation` is zeta; the next law uses the compensated error
``e - zeta``.  In the Lyapunov argument of the published form, V = e^2/2 + zeta^2/2 with
the law acting on e, the -|e g Delta u| term cancels the cross term e g Delta u and the
-(g Delta u)^2/2 term the rest of zeta g Delta u (test below).  For the compensated-error use
the continuous ``form="linear"`` is the consistent one (below).

Properties (tests):

* no saturation: Delta u = 0, so zeta stays where it is inside the sigma-ball and decays as
  -k zeta outside it;
* with the plain law g v = -k_e e (+ the drift), V = e^2/2 + zeta^2/2 obeys
  V_dot <= -k_e e^2 - (k - 1/2) zeta^2 wherever |zeta| >= sigma (the purpose of the
  -|e g Delta u| and -(g Delta u)^2/2 terms);
* the published form is discontinuous at |zeta| = sigma and, once |zeta| < sigma, frozen: from
  the usual zeta(0) = 0 it never leaves 0, even in saturation, and after a saturation episode it
  stays frozen when saturation reappears -- the shortcoming the paper names in Section 1 and
  Remark 4 ("not continuous and can not enforce the compensation function when input saturation
  reappears").

``form="linear"`` (our option, not Chen, Ge, Ren's) is the continuous first-order auxiliary
system of the same family, zeta_dot = -k zeta + g Delta u for every zeta (the zeta dynamics of
the paper's own IDSBC, eqs. 26 and 34, have this form).  With it and the law
g v = -k_e (e - zeta) - k zeta (+ the drift), the compensated error z = e - zeta obeys
z_dot = -k_e z exactly, through saturation: the saturation never enters the error the law sees.

Discretisation: explicit Euler, right-hand side at the start of the step, Delta u from this
step's desired input.  The channel functions (``asbc_*``) are per follower, on scalars, ``@jit``,
with the interface of :mod:`controller.saturation_none`; the channel's limits enter through
``AsbcParams.record(limits)``, the form as the integer code ``ASBC_CHEN2011`` / ``ASBC_LINEAR``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from controller.errors import ConfigError
from controller.jit import jit
from controller.saturation_none import InputLimits, clip_to_interval

__all__ = [
    "AsbcParams",
    "AsbcRecord",
    "AsbcState",
    "ASBC_CHEN2011",
    "ASBC_LINEAR",
    "hard_saturation",
    "auxiliary_rate",
    "asbc_start",
    "asbc_output",
    "asbc_compensation",
    "asbc_step",
]

Form = Literal["chen2011", "linear"]
_FORMS = ("chen2011", "linear")

ASBC_CHEN2011 = 0
"""Record code of ``form="chen2011"``: the published switched system."""
ASBC_LINEAR = 1
"""Record code of ``form="linear"``: zeta_dot = -k zeta + g Delta u for every zeta."""
_FORM_CODES = {"chen2011": ASBC_CHEN2011, "linear": ASBC_LINEAR}


class AsbcRecord(NamedTuple):
    """The auxiliary system as the kernels read it."""

    lower: float  #: lower limit of sat(.) [input unit]
    upper: float  #: upper limit of sat(.) [input unit]
    k: float  #: decay rate k of zeta [1/s]
    sigma: float  #: threshold sigma of the switch of "chen2011" [unit of e]
    form: int  #: ASBC_CHEN2011 or ASBC_LINEAR


@dataclass(frozen=True)
class AsbcParams:
    """Parameters of the auxiliary system (module docstring).

    Attributes:
        limits: the hard limits of sat(.) [input unit]; paper thrust (0, 120) N, elevator +-0.8 rad.
            The controller replaces them by its channel's limits (:meth:`record` with ``limits``).
        k: decay rate k of zeta [1/s], > 1/2 (Chen, Ge, Ren need K - 1/2 > 0); not given; 1.0
            as the paper's k_i23, the decay of its own zeta (eq. 26).
        sigma: threshold sigma of the switch of "chen2011" [unit of e]; small, > 0; 1e-3.
        form: "chen2011" (the published switched system) or "linear" (our continuous option,
            zeta_dot = -k zeta + g Delta u; sigma unused), module docstring.
    """

    limits: InputLimits = InputLimits(-0.8, 0.8)
    k: float = 1.0
    sigma: float = 1e-3
    form: Form = "chen2011"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.k) and self.k > 0.5):
            raise ConfigError(f"ASBC k = {self.k}: must be > 1/2 (Lyapunov condition K - 1/2 > 0)")
        if not (np.isfinite(self.sigma) and self.sigma > 0.0):
            raise ConfigError(f"ASBC sigma = {self.sigma}: must be finite and > 0")
        if self.form not in _FORMS:
            raise ConfigError(f"ASBC form = {self.form!r}: must be one of {_FORMS}")

    def record(self, limits: InputLimits | None = None) -> AsbcRecord:
        """The record for the kernels, with the channel's ``limits`` (None = this object's ``limits``)."""
        lim = self.limits if limits is None else limits
        return AsbcRecord(
            lower=float(lim.lower),
            upper=float(lim.upper),
            k=float(self.k),
            sigma=float(self.sigma),
            form=_FORM_CODES[self.form],
        )


class AsbcState(NamedTuple):
    """State of one follower's ASBC channel."""

    applied: float  #: the applied input sat(v) of the last step [input unit]
    zeta: float  #: the auxiliary state zeta [unit of e]
    delta_u: float  #: the last Delta u = sat(v) - v [input unit]


@jit
def hard_saturation(v: float, rec: AsbcRecord) -> float:
    """sat(v): v clipped onto [lower, upper] [input unit] (NaN stays NaN)."""
    return clip_to_interval(v, rec.lower, rec.upper)


@jit
def auxiliary_rate(zeta: float, error: float, delta_u: float, input_gain: float, rec: AsbcRecord) -> float:
    """zeta_dot of the auxiliary system (module docstring) [unit of e / s].

    Args:
        zeta: auxiliary state [unit of e].
        error: e, the tracking error of the driven state [unit of e].
        delta_u: Delta u = sat(v) - v [input unit].
        input_gain: g [unit of e_dot per input unit].
        rec: k, sigma and the form.
    """
    gdu = input_gain * delta_u
    if rec.form == ASBC_LINEAR:
        return -rec.k * zeta + gdu
    if not abs(zeta) >= rec.sigma:
        return 0.0
    return -rec.k * zeta - (abs(error * gdu) + 0.5 * gdu * gdu) / zeta + gdu


@jit
def asbc_start(initial_input: float, rec: AsbcRecord) -> AsbcState:
    """Applied input sat(initial_input); zeta = 0 (the usual start), Delta u = 0."""
    return AsbcState(hard_saturation(initial_input, rec), 0.0, 0.0)


@jit
def asbc_output(state: AsbcState, rec: AsbcRecord) -> float:
    """The applied input sat(v), inside [lower, upper] [input unit]."""
    return state.applied


@jit
def asbc_compensation(state: AsbcState, rec: AsbcRecord) -> float:
    """zeta: the next law uses the compensated error e - zeta [unit of e]."""
    return state.zeta


@jit
def asbc_step(
    state: AsbcState, desired: float, desired_rate: float, error: float, input_gain: float, dt: float, rec: AsbcRecord
) -> AsbcState:
    """u = sat(desired), Delta u = u - desired, one explicit-Euler step of zeta over dt [s].

    ``desired_rate`` is accepted and unused (ASBC has no input dynamics).
    """
    applied = hard_saturation(desired, rec)
    delta_u = applied - desired
    zeta = state.zeta + dt * auxiliary_rate(state.zeta, error, delta_u, input_gain, rec)
    return AsbcState(applied, zeta, delta_u)
