"""Gaussian radial basis functions of the RBFNN (Section 2.2, eq. 10; Section 4).

    phi_k(Z) = exp(-||Z - C_k||^2 / w^2),  k = 1..l                               (10)

Section 4: l = 10 nodes over Z = (V, alpha, gamma, T, delta_e, q) with centres "evenly spaced" in
[20, 40] x [-0.4, 0.4] x [-0.4, 0.4] x [0, 120] x [-1, 1] x [-0.4, 0.4] and width "about 18".
We read "evenly spaced" as node k (0-based) at ``lower + k/(l-1) (upper - lower)`` in every
dimension at once (a diagonal of the box), and take w = 18.  Inputs are used in their physical
units (m/s, rad, N, rad, rad/s), as printed; T then dominates the distance.

Minimum-parameter learning (MPLNN, eq. 25 and 31) needs only

    phi^T phi = sum_k exp(-2 ||Z - C_k||^2 / w^2),  in (0, l],

provided per follower by the compiled scalar function :func:`phi_norm_sq` (one source for the
kernel and the readable reference, :mod:`controller.jit`) from the basis's record:

    rec = basis.record()                                          # once, at set-up
    phi_sq = phi_norm_sq(V, alpha_f, gamma, T, delta_ef, q, rec)  # each tick, each follower

:func:`basis_vector` (numpy, all followers at once) gives phi itself, for analysis and tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from controller.errors import ConfigError
from controller.jit import jit

__all__ = ["RBF_INPUT_NAMES", "RBFBasis", "RBFRecord", "PAPER_BASIS", "basis_vector", "phi_norm_sq"]

RBF_INPUT_NAMES: tuple[str, ...] = ("V", "alpha", "gamma", "T", "delta_e", "q")
"""Order of the columns of Z: airspeed [m/s], angle of attack [rad], flight-path angle [rad],
thrust [N], elevator [rad], pitch rate [rad/s]."""

# Columns of Z and of the centres, in the order of RBF_INPUT_NAMES.
_COL_V, _COL_ALPHA, _COL_GAMMA, _COL_THRUST, _COL_ELEVATOR, _COL_Q = range(len(RBF_INPUT_NAMES))


@dataclass(frozen=True)
class RBFBasis:
    """Centres and width of the Gaussian basis (10).

    Attributes:
        lower, upper: corners of the box the centres span, one entry per input of Z
            (default: Section 4, in the order of :data:`RBF_INPUT_NAMES`).
        n_nodes: l, the number of nodes (Section 4: 10), >= 2.
        width: n_i, the common width of every node (Section 4: "about 18"), > 0.
        centres: derived, shape (n_nodes, len(lower)), read-only; node k at
            ``lower + k/(n_nodes-1) (upper - lower)``.
    """

    lower: tuple[float, ...] = (20.0, -0.4, -0.4, 0.0, -1.0, -0.4)
    upper: tuple[float, ...] = (40.0, 0.4, 0.4, 120.0, 1.0, 0.4)
    n_nodes: int = 10
    width: float = 18.0
    centres: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lower = np.asarray(self.lower, dtype=float)
        upper = np.asarray(self.upper, dtype=float)
        if lower.ndim != 1 or lower.shape != upper.shape or lower.size == 0:
            raise ConfigError(f"lower and upper must be equal-length sequences, got {self.lower}, {self.upper}")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
            raise ConfigError(f"need finite lower < upper in every dimension, got {self.lower}, {self.upper}")
        if int(self.n_nodes) != self.n_nodes or self.n_nodes < 2:
            raise ConfigError(f"n_nodes must be an integer >= 2, got {self.n_nodes}")
        if not (np.isfinite(self.width) and self.width > 0.0):
            raise ConfigError(f"width must be > 0, got {self.width}")
        fraction = np.arange(self.n_nodes, dtype=float)[:, None] / (self.n_nodes - 1)
        centres = lower + fraction * (upper - lower)
        centres.setflags(write=False)
        object.__setattr__(self, "centres", centres)

    @property
    def n_inputs(self) -> int:
        """m, the dimension of Z."""
        return len(self.lower)

    def record(self) -> RBFRecord:
        """The basis for :func:`phi_norm_sq` (set-up, not per tick).

        Raises:
            ConfigError: unless the basis has the controller's six inputs (:data:`RBF_INPUT_NAMES`).
        """
        if self.n_inputs != len(RBF_INPUT_NAMES):
            raise ConfigError(
                f"the controller feeds the RBF {len(RBF_INPUT_NAMES)} inputs {RBF_INPUT_NAMES}; "
                f"this basis has {self.n_inputs}"
            )
        # A private writable C-ordered copy: every record then has the same numba array type.
        centres = np.array(self.centres, dtype=np.float64, order="C", copy=True)
        return RBFRecord(centres=centres, width_squared=float(self.width) ** 2)


class RBFRecord(NamedTuple):
    """The basis as the compiled :func:`phi_norm_sq` reads it (:meth:`RBFBasis.record`).

    Attributes:
        centres: C_k, float64 (n_nodes, 6), C-contiguous, columns in the order of
            :data:`RBF_INPUT_NAMES` (physical units).
        width_squared: w^2, the squared common width.
    """

    centres: np.ndarray
    width_squared: float


PAPER_BASIS = RBFBasis()
"""The Section 4 basis: 10 nodes, width 18."""


def _squared_distances(Z: np.ndarray, basis: RBFBasis) -> np.ndarray:
    Z = np.asarray(Z, dtype=float)
    if Z.ndim != 2 or Z.shape[1] != basis.n_inputs:
        raise ConfigError(f"Z must have shape (n, {basis.n_inputs}), got {Z.shape}")
    diff = Z[:, None, :] - basis.centres[None, :, :]
    return np.einsum("nkm,nkm->nk", diff, diff)


def basis_vector(Z: np.ndarray, basis: RBFBasis = PAPER_BASIS) -> np.ndarray:
    """phi(Z) of eq. (10) for each follower, shape (n, l), entries in (0, 1].

    Args:
        Z: shape (n, m), one row (V, alpha, gamma, T, delta_e, q) per follower.
    """
    return np.exp(-_squared_distances(Z, basis) / basis.width**2)


@jit
def phi_norm_sq(
    V: float, alpha: float, gamma: float, thrust: float, elevator: float, q: float, rec: RBFRecord
) -> float:
    """phi(Z)^T phi(Z) = sum_k exp(-2 ||Z - C_k||^2 / w^2) for one follower, in (0, l].

    Args:
        V: airspeed [m/s]; alpha: angle of attack [rad] (the filtered alpha_if in the law);
        gamma: flight-path angle [rad]; thrust: T [N]; elevator: delta_e [rad] (filtered
        delta_ief); q: pitch rate [rad/s] -- Z in the order of :data:`RBF_INPUT_NAMES`.
        rec: :meth:`RBFBasis.record`.
    """
    centres = rec.centres
    total = 0.0
    for k in range(centres.shape[0]):
        d_V = V - centres[k, _COL_V]
        d_alpha = alpha - centres[k, _COL_ALPHA]
        d_gamma = gamma - centres[k, _COL_GAMMA]
        d_thrust = thrust - centres[k, _COL_THRUST]
        d_elevator = elevator - centres[k, _COL_ELEVATOR]
        d_q = q - centres[k, _COL_Q]
        distance_sq = (
            d_V * d_V
            + d_alpha * d_alpha
            + d_gamma * d_gamma
            + d_thrust * d_thrust
            + d_elevator * d_elevator
            + d_q * d_q
        )
        total += math.exp(-2.0 * distance_sq / rec.width_squared)
    return total
