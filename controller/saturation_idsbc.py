"""IDSBC, the paper's improved dynamic system, as an input channel (:mod:`controller.saturation_none`).

Built on the equations of :mod:`controller.saturation`, per follower and per step:

    e_u     = u - u_d                        (= e_iT = T - T_bar - zeta_1, eq. 24, since u_d = T_bar + zeta_1)
    u_bar_f = -k24 e_u - g e + u_d_dot - k23 zeta - e_u chi / (2 xi^2)                  (27) / (35)
    u_f    += dt k25 u_bar_f,   zeta += dt (-k23 zeta + Delta_u),   Delta_u = u_dot - u_bar_f
    chi    += dt g23 (e_u^2 / (2 xi^2) - h23 chi)                                        (28) / (36)
    u       = u_mid + u_half tanh(u_f / u_half)                                          (26) / (34)

with u_d the desired input (``desired``), u_d_dot its rate (``desired_rate``), g e the cross term
(``input_gain`` * ``error``: g_iV e_i2 for thrust, b e_i6 for the elevator as the controller
passes it), and zeta the compensation: the law's command is ``u_d - zeta`` (T_bar, delta_bar).
Explicit Euler with every right-hand side at the start of the step, as
:func:`controller.saturation.step_thrust_dynamics`.

The record is :class:`~controller.saturation.IdsbcRecord`, from
``ThrustDynamicsParams().record()`` for thrust (limits (T_min, T_max)) or
``ElevatorDynamicsParams().record()`` for the elevator (limits +-delta_max, the thrust form of
(34)-(36)): one set of functions serves both inputs.
"""

from __future__ import annotations

from controller.errors import ConfigError
from controller.jit import jit
from controller.saturation import (
    IdsbcRecord,
    IdsbcState,
    step_thrust_dynamics,
    thrust_from_intermediate,
    thrust_intermediate,
    thrust_rate_command,
)

__all__ = [
    "IdsbcRecord",
    "IdsbcState",
    "idsbc_start",
    "idsbc_output",
    "idsbc_compensation",
    "idsbc_step",
]


@jit
def idsbc_start(initial_input: float, rec: IdsbcRecord) -> IdsbcState:
    """u_f from the inverse of (26) / (34), zeta = chi_hat = 0: the system delivers ``initial_input``.

    Raises:
        ConfigError: ``initial_input`` not strictly inside (lower, upper) (the map never reaches
            the limits).  ``initial_input = rec.mid`` gives u_f = 0, the paper's zero initial input.
    """
    if initial_input <= rec.lower or initial_input >= rec.upper:
        raise ConfigError("IDSBC initial input must lie strictly inside the channel's limits")
    return IdsbcState(thrust_intermediate(initial_input, rec), 0.0, 0.0)


@jit
def idsbc_output(state: IdsbcState, rec: IdsbcRecord) -> float:
    """u = u_mid + u_half tanh(u_f / u_half) (26) / (34), strictly inside the limits [N or rad]."""
    return thrust_from_intermediate(state.intermediate, rec)


@jit
def idsbc_compensation(state: IdsbcState, rec: IdsbcRecord) -> float:
    """zeta_i1 / zeta_i2: the law's command is ``desired - zeta`` (eqs. 25, 31) [N or rad]."""
    return state.zeta


@jit
def idsbc_step(
    state: IdsbcState, desired: float, desired_rate: float, error: float, input_gain: float, dt: float, rec: IdsbcRecord
) -> IdsbcState:
    """One control period dt [s] of (24)-(28) / (30), (34)-(36) (module docstring).

    e_u = u - u_d (24)/(30), u_bar_f of (27)/(35) with the cross term ``input_gain * error``,
    then one explicit-Euler step of (u_f, zeta, chi_hat).  Units and meaning of the arguments:
    :mod:`controller.saturation_none`.
    """
    e_u = thrust_from_intermediate(state.intermediate, rec) - desired
    rate = thrust_rate_command(e_u, error, input_gain, desired_rate, state.zeta, state.chi_hat, rec)
    return step_thrust_dynamics(state, rate, e_u, dt, rec)
