"""Second-order Butterworth low-pass filter (BLF) of Section 2.1.

    B(s) = omega_c^2 / (s^2 + a omega_c s + omega_c^2),   a = 1.414 (printed), omega_c = 1 rad/s

The paper prints 1/(s^2 + 1.414 s + 1), i.e. omega_c = 1 rad/s and a = 1.414 (the exact
Butterworth value is sqrt(2) = 1.41421...); both are parameters.  The filtered alpha_if and
delta_ief replace alpha_i and delta_ie where an algebraic loop would appear (the RBF inputs).

Realisation: states (y, y_dot), continuous  x_dot = A x + B u,  y = x[0] with
A = [[0, 1], [-omega_c^2, -a omega_c]], B = [0, omega_c^2].

Discretisation: exact zero-order hold at the control step h (scipy.signal.cont2discrete
method "zoh"): Ad = expm(A h), Bd = int_0^h expm(A s) ds B.  Chosen because the controller
holds each sample for one step, so the filter output is exact at the sample instants for
piecewise-constant input, and because y[k] = C x[k] does not depend on u[k] (no feed-through),
which is what removes the algebraic loop.  The step follows dlsim's convention: the output
y[k] = C x[k] is read *before* the step, then the state advances x[k+1] = Ad x[k] + Bd u[k].

Code (one source for the compiled kernel and the readable reference, :mod:`controller.jit`): one
filter of one scalar signal of one follower is a :class:`ButterworthState` x[k] = (y[k], y_dot[k]):

    rec = params.record(dt)                   # once, at set-up: the entries of Ad, Bd
    state = butterworth_start(u0)             # initial="first_sample": y = u0, y_dot = 0
    each tick k:  y = state.y                 # y[k], the filtered signal (independent of u[k])
                  state = butterworth_step(state, u, rec)   # x[k+1] from x[k] and u[k]

The paper's zero initial state is ``ButterworthState(0.0, 0.0)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.linalg import expm

from controller.errors import ConfigError
from controller.jit import jit

__all__ = [
    "ButterworthParams",
    "ButterworthRecord",
    "ButterworthState",
    "continuous_state_space",
    "discrete_state_space",
    "butterworth_start",
    "butterworth_step",
]


class ButterworthRecord(NamedTuple):
    """The exact-ZOH matrices at one step, entry by entry (:meth:`ButterworthParams.record`).

    Ad = [[ad00, ad01], [ad10, ad11]] (dimensionless, [s], [1/s], dimensionless) and
    Bd = [bd0, bd1] (dimensionless, [1/s]) act on the state (y, y_dot):
    x[k+1] = Ad x[k] + Bd u[k].
    """

    ad00: float
    ad01: float
    ad10: float
    ad11: float
    bd0: float
    bd1: float


class ButterworthState(NamedTuple):
    """One filter's state x[k].

    Attributes:
        y: the output y[k] = C x[k] [unit of the input].
        y_rate: its rate y_dot[k] [unit of the input / s].
    """

    y: float
    y_rate: float


@dataclass(frozen=True)
class ButterworthParams:
    """Parameters of the BLF.

    Attributes:
        cutoff: omega_c [rad/s], > 0; paper 1 rad/s.
        s_coefficient: a in s^2 + a omega_c s + omega_c^2 (a = 2 zeta), > 0; paper 1.414.
    """

    cutoff: float = 1.0
    s_coefficient: float = 1.414

    def __post_init__(self) -> None:
        for name, value in (("cutoff", self.cutoff), ("s_coefficient", self.s_coefficient)):
            if not (np.isfinite(value) and value > 0.0):
                raise ConfigError(f"Butterworth {name} must be finite and > 0, got {value}")

    def record(self, dt: float) -> ButterworthRecord:
        """The entries of (Ad, Bd) of :func:`discrete_state_space` at step dt [s] > 0 (set-up)."""
        ad, bd = discrete_state_space(self, dt)
        return ButterworthRecord(
            ad00=float(ad[0, 0]),
            ad01=float(ad[0, 1]),
            ad10=float(ad[1, 0]),
            ad11=float(ad[1, 1]),
            bd0=float(bd[0]),
            bd1=float(bd[1]),
        )


def continuous_state_space(params: ButterworthParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of the realisation in the module docstring, shapes (2,2), (2,1), (1,2), (1,1)."""
    w = params.cutoff
    a = np.array([[0.0, 1.0], [-w * w, -params.s_coefficient * w]])
    b = np.array([[0.0], [w * w]])
    c = np.array([[1.0, 0.0]])
    d = np.zeros((1, 1))
    return a, b, c, d


def discrete_state_space(params: ButterworthParams, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold (Ad (2,2), Bd (2,)) at step dt [s], via expm of the augmented matrix."""
    if not (np.isfinite(dt) and dt > 0.0):
        raise ConfigError(f"filter step dt must be > 0, got {dt}")
    a, b, _, _ = continuous_state_space(params)
    augmented = np.zeros((3, 3))
    augmented[:2, :2] = a * dt
    augmented[:2, 2:] = b * dt
    phi = expm(augmented)
    return phi[:2, :2].copy(), phi[:2, 2].copy()


@jit
def butterworth_start(u: float) -> ButterworthState:
    """The state at the first sample u0 (initial="first_sample", steady state): y = u0, y_dot = 0."""
    return ButterworthState(u, 0.0)


@jit
def butterworth_step(state: ButterworthState, u: float, rec: ButterworthRecord) -> ButterworthState:
    """x[k+1] = Ad x[k] + Bd u[k] for the input sample u[k].

    The output at step k is ``state.y`` read *before* this call (y[k] depends on u[0..k-1] only,
    and on u[0] through the initial state with :func:`butterworth_start`).

    Returns:
        x[k+1].
    """
    y = state.y
    y_rate = state.y_rate
    return ButterworthState(
        y * rec.ad00 + (rec.ad01 * y_rate + rec.bd0 * u),
        rec.ad10 * y + (rec.ad11 * y_rate + rec.bd1 * u),
    )
