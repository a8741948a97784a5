"""A plain consensus formation law with velocity feed-forward, after Ren and Beard: a position law flown by the
testbed without forking it.

Follower i flies towards the inertial velocity

    v_i* = v_hat_L,i - k_leader (p_i - p_hat_L,i - d_i) - k_consensus sum_j a_ij ((p_i - d_i) - (p_j - d_j))

where p_hat_L,i, v_hat_L,i are its own estimate of the virtual leader (the testbed's fixed-time distributed
observer), d_i its slot offset (leader-fixed), and j runs over the followers it hears (its in-neighbours of the
communication graph).  The relative velocity v_i* - v_hat_L,i is bounded by ``max_relative_speed``; the command
is the speed and flight-path angle of v_i*:  V_bar = |v_i*|, gamma_bar = atan2(v*_z, v*_x).  No collision
avoidance: this is the textbook baseline (W. Ren, R. W. Beard, Distributed Consensus in Multi-vehicle
Cooperative Control, Springer 2008, ch. 7, consensus-based formation with a reference state).

Registering: importing this module registers the law as ``consensus``.  A scenario names it with
``controller: {position_law: consensus, law_params: {k_leader: 0.3}}``.  To fly it from the command line (and
in a sweep's worker processes), name the module in ``FORMATION_LAWS``:

    FORMATION_LAWS=examples/consensus_law.py formation run my_scenario.yaml

An installed package would instead declare an entry point in the group ``formation_testbed.position_laws``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.errors import ConfigError
from controller.law_registry import LawCommand, LawInputs, PositionLawSpec, register_position_law


@dataclass(frozen=True)
class ConsensusParams:
    """Gains [1/s] towards the own leader estimate and towards the neighbours, and the relative-speed bound [m/s]."""

    k_leader: float = 0.3
    k_consensus: float = 0.2
    max_relative_speed: float = 3.0

    def __post_init__(self) -> None:
        for name in ("k_leader", "k_consensus", "max_relative_speed"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name} = {value!r}: must be a finite number >= 0")


def consensus_command(inputs: LawInputs, params: ConsensusParams) -> LawCommand:
    """The law for every follower at once: row i reads only follower i's own row and its in-neighbours' edges."""
    own_error = inputs.position_m - inputs.leader_position_m - inputs.slot_m  # (n, 2)
    receiver = np.repeat(np.arange(inputs.n), np.diff(inputs.neighbour_offsets))  # (E,) the receiver of each edge
    disagreement = np.zeros_like(own_error)
    np.add.at(
        disagreement,
        receiver,
        (inputs.position_m[receiver] - inputs.slot_m[receiver])
        - (inputs.neighbour_position_m - inputs.neighbour_slot_m),
    )
    relative = -params.k_leader * own_error - params.k_consensus * disagreement
    speed = np.linalg.norm(relative, axis=1)
    scale = np.where(speed > params.max_relative_speed, params.max_relative_speed / np.maximum(speed, 1e-12), 1.0)
    desired = inputs.leader_velocity_mps + relative * scale[:, None]
    return LawCommand(
        speed_mps=np.hypot(desired[:, 0], desired[:, 1]),
        flight_path_rad=np.arctan2(desired[:, 1], desired[:, 0]),
        columns={
            "leader_error_m": np.linalg.norm(own_error, axis=1),
            "disagreement_m": np.linalg.norm(disagreement, axis=1),
        },
    )


register_position_law(
    PositionLawSpec(
        "consensus",
        "consensus with velocity feed-forward after Ren and Beard (examples/consensus_law.py)",
        command=consensus_command,
        params_type=ConsensusParams,
        columns=(
            ("leader_error_m", "|p_i - p_hat_L,i - d_i|: the slot error against the own leader estimate [m]"),
            ("disagreement_m", "|sum_j a_ij ((p_i - d_i) - (p_j - d_j))|: the disagreement with the neighbours [m]"),
        ),
    )
)
