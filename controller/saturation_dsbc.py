"""DSBC: the input dynamic system "in integral form" the paper compares against (its ref. [27]).

What the paper says of [27] (Sections 1, 3.2.2 Remark 4, 4): "by designing an intermediate
control law, a novel input dynamic system was designed in an integral form ... to generate the
input signals that fulfill the saturation"; it handles symmetric limits only; it has "the
time-varying upper-bounded problem that will lead to insufficient input in the primary stage";
IDSBC (eqs. 26-28) is "inspired by" it.  The paper's reference list is not in our text, so
**we could not confirm which paper [27] is**.  We implement a published construction that
matches those descriptions:

* smooth saturation model  u = g(v) = u_M tanh(v / u_M)  (|u| < u_M for every v; used in
  C. Wen, J. Zhou, Z. Liu, H. Su, "Robust adaptive control of uncertain nonlinear systems in the
  presence of input saturation and external disturbance", IEEE TAC 56(7), 1672-1678, 2011,
  and in M. Chen, G. Tao, B. Jiang, "Dynamic surface control using neural networks for a class
  of uncertain nonlinear systems with input saturation", IEEE TNNLS 26(9), 2086-2097, 2015);
* input dynamic system in integral form  v_dot = -c v + omega,  c > 0, with omega the
  intermediate ("auxiliary") control law (Chen, Tao, Jiang 2015; the same construction in
  M. Chen, S. S. Ge, B. V. E. How, "Robust adaptive neural network control for a class of
  uncertain MIMO nonlinear systems with input nonlinearities", IEEE TNN 21(5), 796-812, 2010);
* the intermediate law of the last backstepping step of those designs, with z = v - u_d:

      omega = c v - k (v - u_d) + u_d_dot - g e                                          (*)

  (u_d: the desired input, i.e. the previous step's virtual control for v; g e: the cross
  term with the previous error, passed as ``input_gain`` * ``error``).

Of these papers only the first page of Chen, Tao, Jiang (2015) (title, abstract, page 2086) was
reachable from here; the forms and the other bibliographic details above are from the
literature as we know it, **unverified against the full texts, and we give no equation
numbers**.

Why this design has the paper's "time-varying upper bound / insufficient input" (shown
numerically in ``tests/unit/controller/test_variants.py``):

1. The loop drives v, not u, to u_d (the plant sees g(v) = g_mu v with the mean-value gain
   g_mu = sech^2(v_mu / u_M) in (0, 1], treated as an unknown gain).  At rest the delivered
   input is u_M tanh(u_d / u_M) < u_d: the deficit is 0.33 % of u_d at |u_d| = 0.1 u_M, 13.7 %
   at 0.7 u_M and 24 % at u_M.  So the input falls short exactly when large inputs are needed,
   in the primary stage (Fig. 9: T near its limit at the beginning); IDSBC's loop inverts its
   tanh and delivers u_d at rest.
2. The dynamic system itself: with v(0) = v0 and any intermediate signal |omega| <= omega_bar,
   |v(t)| <= |v0| e^{-ct} + (omega_bar / c)(1 - e^{-ct}), hence

       |u(t)| <= u_bar(t) = u_M tanh((|v0| e^{-ct} + omega_bar (1 - e^{-ct}) / c) / u_M),

   a bound that starts at |u(0)| and grows with time (:func:`reachable_input_bound`, exact
   for the Euler-discretised system as :func:`reachable_input_bound_discrete`; both are numpy
   analysis helpers over arrays of times or steps, not kernels).

Limits: symmetric only, (-u_M, u_M): the channel's limits enter through
``DsbcParams.record(limits)`` (u_M = limits.upper); asymmetric limits raise ConfigError.  No
compensation signal (:func:`dsbc_compensation` is 0): the model error sat(v) - g(v) is left to
the robust terms in the published designs.  Discretisation: explicit Euler, right-hand side at
the start of the step.  The channel functions (``dsbc_*``) are per follower, on scalars,
``@jit``, with the interface of :mod:`controller.saturation_none`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from controller.errors import ConfigError
from controller.jit import jit
from controller.saturation_none import InputLimits, clip_to_interval

__all__ = [
    "DsbcParams",
    "DsbcRecord",
    "DsbcState",
    "saturation_model",
    "saturation_model_inverse",
    "dsbc_intermediate_law",
    "dsbc_step_intermediate",
    "dsbc_start",
    "dsbc_output",
    "dsbc_compensation",
    "dsbc_step",
    "reachable_input_bound",
    "reachable_input_bound_discrete",
]


class DsbcRecord(NamedTuple):
    """The DSBC input dynamic system as the kernels read it [u: the input unit]."""

    u_max: float  #: the symmetric limit u_M [u]
    open_lower: float  #: nextafter(-u_M, 0): the smallest value g(v) returns [u]
    open_upper: float  #: nextafter(u_M, 0): the largest value g(v) returns [u]
    c: float  #: leak rate c of v_dot = -c v + omega [1/s]
    k: float  #: gain k of the intermediate law (*) [1/s]


@dataclass(frozen=True)
class DsbcParams:
    """Parameters of the DSBC input dynamic system (module docstring).

    Attributes:
        u_max: the symmetric limit u_M [input unit]; paper elevator 0.8 rad.  The controller
            replaces it by its channel's limit (:meth:`record` with ``limits``).
        c: leak rate c of v_dot = -c v + omega [1/s]; not given; 1.0.
        k: gain k of the intermediate law (*) [1/s]; not given; 5.0, as the paper's k_i24
            (the same role in eq. 27).
    """

    u_max: float = 0.8
    c: float = 1.0
    k: float = 5.0

    def __post_init__(self) -> None:
        bad = {
            k: v for k, v in {"u_max": self.u_max, "c": self.c, "k": self.k}.items() if not (np.isfinite(v) and v > 0.0)
        }
        if bad:
            raise ConfigError(f"DSBC parameters must be finite and > 0: {bad}")

    @classmethod
    def from_limits(cls, limits: InputLimits, c: float = 1.0, k: float = 5.0) -> DsbcParams:
        """Parameters for symmetric ``limits``; ConfigError if they are not symmetric."""
        if not limits.symmetric:
            raise ConfigError(f"DSBC handles symmetric limits only, got ({limits.lower}, {limits.upper})")
        return cls(u_max=limits.upper, c=c, k=k)

    def record(self, limits: InputLimits | None = None) -> DsbcRecord:
        """The record for the kernels, with u_M = ``limits.upper`` (the channel's limits; None =
        this object's ``u_max``).

        Raises:
            ConfigError: ``limits`` not symmetric (DSBC handles (-u_M, u_M) only).
        """
        u_max = self.u_max if limits is None else DsbcParams.from_limits(limits, self.c, self.k).u_max
        return DsbcRecord(
            u_max=float(u_max),
            open_lower=float(np.nextafter(-u_max, 0.0)),
            open_upper=float(np.nextafter(u_max, 0.0)),
            c=float(self.c),
            k=float(self.k),
        )


class DsbcState(NamedTuple):
    """State of one follower's DSBC dynamic system."""

    intermediate: float  #: v, the intermediate signal of u = g(v) [input unit]


@jit
def saturation_model(v: float, rec: DsbcRecord) -> float:
    """g(v) = u_M tanh(v / u_M) [input unit], clipped to the open interval (-u_M, u_M) (tanh rounds to 1)."""
    return clip_to_interval(rec.u_max * math.tanh(v / rec.u_max), rec.open_lower, rec.open_upper)


@jit
def saturation_model_inverse(u: float, rec: DsbcRecord) -> float:
    """v = u_M artanh(u / u_M) for |u| < u_M [input unit]; +-inf on a limit, NaN beyond (as numpy)."""
    x = u / rec.u_max
    if x == 1.0 or x == -1.0:
        return x * math.inf
    if not abs(x) < 1.0:
        return math.nan
    return rec.u_max * math.atanh(x)


@jit
def dsbc_intermediate_law(
    state: DsbcState, desired: float, desired_rate: float, error: float, input_gain: float, rec: DsbcRecord
) -> float:
    """omega = c v - k (v - u_d) + u_d_dot - g e (*) [input unit / s]."""
    v = state.intermediate
    return rec.c * v - rec.k * (v - desired) + desired_rate - input_gain * error


@jit
def dsbc_step_intermediate(state: DsbcState, omega: float, dt: float, rec: DsbcRecord) -> DsbcState:
    """The dynamic system driven by a given intermediate signal omega [input unit / s]: one
    explicit-Euler step v += dt (-c v + omega) over dt [s]."""
    v = state.intermediate
    return DsbcState(v + dt * (-rec.c * v + omega))


@jit
def dsbc_start(initial_input: float, rec: DsbcRecord) -> DsbcState:
    """v = u_M artanh(u0 / u_M): the system delivers ``initial_input``.

    Raises:
        ConfigError: ``initial_input`` not strictly inside (-u_M, u_M).
    """
    if abs(initial_input) >= rec.u_max:
        raise ConfigError("DSBC initial input must lie strictly inside +-u_max")
    return DsbcState(saturation_model_inverse(initial_input, rec))


@jit
def dsbc_output(state: DsbcState, rec: DsbcRecord) -> float:
    """u = u_M tanh(v / u_M), strictly inside (-u_M, u_M) [input unit]."""
    return saturation_model(state.intermediate, rec)


@jit
def dsbc_compensation(state: DsbcState, rec: DsbcRecord) -> float:
    """DSBC has no compensation signal: 0."""
    return 0.0


@jit
def dsbc_step(
    state: DsbcState, desired: float, desired_rate: float, error: float, input_gain: float, dt: float, rec: DsbcRecord
) -> DsbcState:
    """omega from (*), then one explicit-Euler step of v over dt [s] (arguments:
    :mod:`controller.saturation_none`)."""
    omega = dsbc_intermediate_law(state, desired, desired_rate, error, input_gain, rec)
    return dsbc_step_intermediate(state, omega, dt, rec)


def _saturation_model_array(v: np.ndarray, rec: DsbcRecord) -> np.ndarray:
    """:func:`saturation_model` element-wise (analysis helper), float array of the shape of v."""
    a = np.asarray(v, dtype=float)
    return np.array([saturation_model(float(x), rec) for x in a.ravel()], dtype=float).reshape(a.shape)


def reachable_input_bound(t: np.ndarray, v0: float, omega_bar: float, rec: DsbcRecord) -> np.ndarray:
    """u_bar(t) = u_M tanh((|v0| e^{-ct} + omega_bar (1 - e^{-ct}) / c) / u_M) (module docstring, 2).

    The largest |u(t)| the continuous system v_dot = -c v + omega can reach from v(0) = v0 with
    |omega| <= omega_bar; attained by omega = omega_bar sign(v0).  t [s], any shape; numpy
    analysis helper (not a kernel).
    """
    decay = np.exp(-rec.c * np.asarray(t, dtype=float))
    return _saturation_model_array(abs(v0) * decay + omega_bar * (1.0 - decay) / rec.c, rec)


def reachable_input_bound_discrete(
    steps: np.ndarray, dt: float, v0: float, omega_bar: float, rec: DsbcRecord
) -> np.ndarray:
    """The bound of :func:`reachable_input_bound` for the Euler system after ``steps`` steps of dt [s].

    v_{m+1} = (1 - c dt) v_m + dt omega_m gives |v_m| <= a^m |v0| + omega_bar (1 - a^m) / c with
    a = 1 - c dt (0 < c dt < 1), attained by omega_m = omega_bar sign(v0).  Numpy analysis helper.
    """
    a = 1.0 - rec.c * dt
    if not 0.0 < a < 1.0:
        raise ConfigError(f"need 0 < c dt < 1, got c dt = {rec.c * dt}")
    am = a ** np.asarray(steps, dtype=float)
    return _saturation_model_array(abs(v0) * am + omega_bar * (1.0 - am) / rec.c, rec)
