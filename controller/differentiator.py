"""Fixed-time first-order differentiator (replaces the unavailable ref. [47] of Sections 3.2.2-3.2.3).

The paper obtains the derivatives of the virtual commands (x_bar_i2, x_bar_i4, x_bar_i5,
x_bar_i6, T_bar_i, delta_bar_ie) "by the differentiator in [47]", which is not available.  We use
the *uniform robust exact differentiator* (URED) of

    E. Cruz-Zavala, J. A. Moreno, L. M. Fridman, "Uniform robust exact differentiator",
    IEEE Trans. Automatic Control 56(11):2727-2733, 2011,

whose convergence time is bounded uniformly in the initial error (fixed time):

    z1_dot = -k1 phi1(z1 - f) + z2,        z2_dot = -k2 phi2(z1 - f),
    phi1(e) = mu1 |e|^(1/2) sign e + mu2 |e|^(3/2) sign e,
    phi2(e) = phi1'(e) phi1(e) = mu1^2/2 sign e + 2 mu1 mu2 e + 3/2 mu2^2 |e|^2 sign e,

z1 estimates f and z2 estimates f_dot for |f_ddot| <= L.  With mu2 = 0 it is Levant's robust
exact differentiator; the gains follow Levant's rule (Levant 2003, Int. J. Control 76(9-10)):
k1 = 1.5 sqrt(L) and k2/2 = 1.1 L (the sign term of phi2 carries mu1^2/2 = 1/2).

Discretisation (our choice): implicit (backward) Euler at each sample, as proposed for sliding-
mode systems by V. Acary and B. Brogliato, "Implicit Euler numerical scheme and chattering-free
implementation of sliding mode systems", Systems & Control Letters 59(5):284-293, 2010.  With
h the step and f+ the new sample, e+ = z1+ - f+ solves the monotone (set-valued at 0) equation

    e+ + h k1 phi1(e+) + h^2 k2 phi2(e+)  ∋  w := z1 + h z2 - f+,

which has exactly one solution for every w (each term is non-decreasing): e+ = 0 when
|w| <= h^2 k2 mu1^2 / 2, otherwise s = |e+|^(1/2) is the unique positive root of a quartic that is
increasing and convex on s >= 0, found by Newton's method from an upper bound (:func:`implicit_sign_root`).
Then z1+ = f+ + e+ and z2+ = (z1+ - z1)/h + k1 phi1(e+).  The scheme is unconditionally stable
(no step-size limit even for the |e|^(3/2), |e|^2 terms of large initial errors), and the
sign term produces no numerical chattering: once converged on a signal whose second
difference satisfies |f_ddot| <= 1.1 L, e+ = 0 exactly, z1 = f and z2 is the backward difference
(f_k - f_(k-1))/h (error h/2 |f_ddot|); larger steps of the input (noise, jumps) are absorbed with
z2 moving by at most about h k2/2 per step for small errors.

``kind="linear"``: the second-order linear observer z1_dot = -2 zeta omega (z1 - f) + z2,
z2_dot = -omega^2 (z1 - f) (transfer function f -> z2: omega^2 s / (s^2 + 2 zeta omega s + omega^2)),
discretised by the same implicit Euler step (closed form).

Bounded output: ``derivative_limit`` (None = off) clips the returned estimate, not the state.

Code (one source for the compiled kernel and the readable reference, :mod:`controller.jit`): one
differentiator of one scalar signal of one follower is a :class:`DifferentiatorState` (z1, z2); the
per-tick functions are scalar and allocate nothing:

    rec = params.record(dt)                          # once, at set-up: every dt-dependent constant
    state = differentiator_start(f0)                 # initial="first_sample": z1 = f0, z2 = 0
    state = differentiator_step(state, f, rec)       # each later sample f = f(t + dt)
    rate = differentiator_output(state, rec)         # z2, clipped to +-derivative_limit

The paper's zero initial state (z1 = z2 = 0 one step before the first sample) is
``DifferentiatorState(0.0, 0.0)`` stepped with the first sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from controller.errors import ConfigError
from controller.jit import jit

__all__ = [
    "URED",
    "LINEAR",
    "DifferentiatorParams",
    "DifferentiatorRecord",
    "DifferentiatorState",
    "implicit_sign_root",
    "differentiator_start",
    "differentiator_step",
    "differentiator_output",
]

URED = 0
""":attr:`DifferentiatorRecord.kind` of ``kind="ured"``."""
LINEAR = 1
""":attr:`DifferentiatorRecord.kind` of ``kind="linear"``."""

_KIND_CODES = {"ured": URED, "linear": LINEAR}
_NEWTON_MAX_ITERATIONS = 60


@jit
def implicit_sign_root(w: float, a0: float, a1: float, a2: float, a3: float, a4: float) -> float:
    """Solve ``a2 e + sign(e) (a0 + a1 |e|^(1/2) + a3 |e|^(3/2) + a4 |e|^2) ∋ w`` for the scalar e.

    sign(0) is the interval [-1, 1], so e = 0 whenever |w| <= a0 (and for w = NaN).  Otherwise
    s = |e|^(1/2) > 0 is the root of P(s) = a4 s^4 + a3 s^3 + a2 s^2 + a1 s - (|w| - a0),
    increasing and convex on s >= 0; Newton's method from the upper bound
    min_j ((|w| - a0)/a_j)^(1/j) (over the a_j > 0) decreases monotonically to it (the bound is
    within a factor 4 of the root).  Newton stops when its step is <= 1e-15 s + 1e-300, or after
    60 steps.

    Args:
        w: right-hand side.
        a0..a4: coefficients >= 0, a2 > 0 (units such that every term has the unit of w).

    Returns:
        e, with the sign of w.
    """
    r = abs(w) - a0
    if not r > 0.0:
        return 0.0
    s = math.sqrt(r / a2)
    if a1 > 0.0:
        bound = r / a1
        if bound < s:
            s = bound
    if a3 > 0.0:
        bound = (r / a3) ** (1.0 / 3.0)
        if bound < s:
            s = bound
    if a4 > 0.0:
        bound = (r / a4) ** 0.25
        if bound < s:
            s = bound
    for _ in range(_NEWTON_MAX_ITERATIONS):
        s2 = s * s
        p = ((a4 * s + a3) * s + a2) * s2 + a1 * s - r
        dp = ((4.0 * a4 * s + 3.0 * a3) * s + 2.0 * a2) * s + a1
        step = p / dp if dp > 0.0 else 0.0
        s = s - step
        if s < 0.0:
            s = 0.0
        if abs(step) <= 1e-15 * s + 1e-300:
            break
    return math.copysign(s * s, w)


class DifferentiatorRecord(NamedTuple):
    """The constants of one differentiator at one step, for the compiled functions
    (:meth:`DifferentiatorParams.record`).

    Attributes:
        kind: :data:`URED` or :data:`LINEAR`.
        dt: h, the step [s].
        k1: 1.5 sqrt(L) (URED) or 2 zeta omega (linear) [1/s^(1/2) or 1/s].
        k2: 2.2 L (URED) or omega^2 (linear).
        linear_denominator: 1 + h k1 + h^2 k2 (linear kind: e+ = w / it).
        a0, a1, a2, a3, a4: coefficients of the implicit URED equation for e+ in
            :func:`implicit_sign_root`: h^2 k2 mu1^2 / 2, h k1 mu1, 1 + 2 h^2 k2 mu1 mu2,
            h k1 mu2, 3/2 h^2 k2 mu2^2.
        mu1, mu2: the URED weights (phi1 of the module docstring).
        has_limit: 1 if the output is clipped, else 0.
        limit: derivative_limit [signal/s] (0.0 when has_limit is 0).
    """

    kind: int
    dt: float
    k1: float
    k2: float
    linear_denominator: float
    a0: float
    a1: float
    a2: float
    a3: float
    a4: float
    mu1: float
    mu2: float
    has_limit: int
    limit: float


class DifferentiatorState(NamedTuple):
    """One differentiator's state at the last sample.

    Attributes:
        value: z1, the estimate of the signal [signal].
        derivative: z2, the unclipped estimate of its derivative [signal/s].
    """

    value: float
    derivative: float


@dataclass(frozen=True)
class DifferentiatorParams:
    """Gains of the differentiator (module docstring).

    Attributes:
        kind: "ured" (fixed-time, Cruz-Zavala et al. 2011) or "linear".
        lipschitz: L, the assumed bound on |f_ddot| [signal/s^2] (URED); sets k1 = 1.5 sqrt(L),
            k2 = 2.2 L.  Default 10: the commands' second derivatives are not known a priori;
            a scenario should set it per command.
        mu1: weight of the |e|^(1/2) term (URED), dimensionless; 1.
        mu2: weight of the |e|^(3/2) term [1/signal] (URED), > 0 gives fixed time; 0.5.
        bandwidth: omega [rad/s] of the linear kind; 20 rad/s (about 10x the inner loops).
        damping: zeta of the linear kind; 1.0 (critically damped, no overshoot on a ramp).
        derivative_limit: clip of the returned estimate [signal/s], None = no clip.
    """

    kind: Literal["ured", "linear"] = "ured"
    lipschitz: float = 10.0
    mu1: float = 1.0
    mu2: float = 0.5
    bandwidth: float = 20.0
    damping: float = 1.0
    derivative_limit: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("ured", "linear"):
            raise ConfigError(f"differentiator kind must be 'ured' or 'linear', got {self.kind!r}")
        positive = {"lipschitz": self.lipschitz, "mu1": self.mu1, "bandwidth": self.bandwidth, "damping": self.damping}
        for name, value in positive.items():
            if not (np.isfinite(value) and value > 0.0):
                raise ConfigError(f"differentiator {name} must be finite and > 0, got {value}")
        if not (np.isfinite(self.mu2) and self.mu2 >= 0.0):
            raise ConfigError(f"differentiator mu2 must be finite and >= 0, got {self.mu2}")
        if self.derivative_limit is not None and not (self.derivative_limit > 0.0):
            raise ConfigError(f"derivative_limit must be None or > 0, got {self.derivative_limit}")

    @property
    def k1(self) -> float:
        """k1: 1.5 sqrt(L) (URED) or 2 zeta omega (linear)."""
        if self.kind == "linear":
            return 2.0 * self.damping * self.bandwidth
        return 1.5 * math.sqrt(self.lipschitz)

    @property
    def k2(self) -> float:
        """k2: 2.2 L (URED) or omega^2 (linear)."""
        if self.kind == "linear":
            return self.bandwidth**2
        return 2.2 * self.lipschitz

    def record(self, dt: float) -> DifferentiatorRecord:
        """The constants the compiled functions need at step dt [s] > 0 (set-up, not per tick)."""
        if not (np.isfinite(dt) and dt > 0.0):
            raise ConfigError(f"differentiator step dt must be finite and > 0, got {dt}")
        h = float(dt)
        k1, k2 = float(self.k1), float(self.k2)
        mu1, mu2 = float(self.mu1), float(self.mu2)
        limit = self.derivative_limit
        return DifferentiatorRecord(
            kind=_KIND_CODES[self.kind],
            dt=h,
            k1=k1,
            k2=k2,
            linear_denominator=1.0 + h * k1 + h * h * k2,
            a0=0.5 * h * h * k2 * mu1**2,
            a1=h * k1 * mu1,
            a2=1.0 + 2.0 * h * h * k2 * mu1 * mu2,
            a3=h * k1 * mu2,
            a4=1.5 * h * h * k2 * mu2**2,
            mu1=mu1,
            mu2=mu2,
            has_limit=0 if limit is None else 1,
            limit=0.0 if limit is None else float(limit),
        )


@jit
def differentiator_start(signal: float) -> DifferentiatorState:
    """The state at the first sample f0 (initial="first_sample"): z1 = f0, z2 = 0."""
    return DifferentiatorState(signal, 0.0)


@jit
def differentiator_step(state: DifferentiatorState, signal: float, rec: DifferentiatorRecord) -> DifferentiatorState:
    """One implicit Euler step of length rec.dt to the new sample f+ = ``signal`` (module docstring).

    w = z1 + h z2 - f+;  e+ solves e+ + h k1 phi1(e+) + h^2 k2 phi2(e+) ∋ w (linear kind:
    e+ = w / (1 + h k1 + h^2 k2), phi1(e) = e);  z1+ = f+ + e+,  z2+ = (z1+ - z1)/h + k1 phi1(e+).

    Returns:
        the state at the new sample.
    """
    h = rec.dt
    z1 = state.value
    w = z1 + h * state.derivative - signal
    if rec.kind == LINEAR:
        e = w / rec.linear_denominator
        phi1 = e
    else:
        e = implicit_sign_root(w, rec.a0, rec.a1, rec.a2, rec.a3, rec.a4)
        magnitude = abs(e)
        phi1 = math.sqrt(magnitude) * (rec.mu1 + rec.mu2 * magnitude)
        if e < 0.0:
            phi1 = -phi1
    z1_new = signal + e
    return DifferentiatorState(z1_new, (z1_new - z1) / h + rec.k1 * phi1)


@jit
def differentiator_output(state: DifferentiatorState, rec: DifferentiatorRecord) -> float:
    """The derivative estimate z2 [signal/s], clipped to +-rec.limit if rec.has_limit (NaN passes)."""
    z2 = state.derivative
    if rec.has_limit == 1:
        if z2 > rec.limit:
            return rec.limit
        if z2 < -rec.limit:
            return -rec.limit
    return z2
