"""Formation slots in the leader's frame that turns with its course, and their feed-forward, vectorised.

The plan's turn findings and the figures read these (``docs/three-d.md``); the kernel computes the same per follower
from its own leader estimate (:mod:`controller.slot_track`, tested against this).  The 2-D law keeps its slots
d_il fixed in the inertial frame, which is the same thing for a leader that does not turn.

Frames (``docs/three-d.md``, "Frames and signs"): inertial x forward, y left, z up; the leader's frame is the inertial
one turned by the leader's course chi_L about the vertical (z) axis, so a slot d = [d_x, d_y, d_z] is d_x ahead of the
leader, d_y to its left and d_z above it (level: the frame does not bank or pitch with the leader).  With
omega_L = chi_L' z_hat:

    p_i* = p_L + R(chi_L) d_i
    v_i* = v_L + omega_L x R(chi_L) d_i
    a_i* = a_L + omega_L' x R(chi_L) d_i + omega_L x (omega_L x R(chi_L) d_i)

(the rigid-body kinematics of a point fixed in a frame rotating about a vertical axis; d_i constant).  In a level
turn of radius R a slot d_y outward of the turn flies on a circle of radius R + d_y at the leader's rate, so at
V_i = V_L (1 + d_y / R) and banks tan(phi_i) = omega_L V_i / g (:func:`coordinated_bank`).

``rotating=False`` gives inertial slots, p_i* = p_L + d_i, v_i* = v_L, a_i* = a_L, the 2-D law's convention.

Pure numpy (no numba, no testbed, no bridge imports), vectorised over time and followers: the leader's arrays have
a leading time axis K, the slots a follower axis N, and the results are (K, N, 3).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["SlotStates", "rotation_about_vertical", "slot_states", "coordinated_bank", "GRAVITY"]

GRAVITY = 9.80665
"""Standard gravity [m/s^2]."""


class SlotStates(NamedTuple):
    """Where each slot is, and its first two derivatives: each (K, N, 3)."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


def rotation_about_vertical(chi: np.ndarray) -> np.ndarray:
    """R(chi) [(K, 3, 3)]: the leader's frame to the inertial one, a turn by chi about z (counter-clockwise seen
    from above, chi from +x towards +y)."""
    c, s = np.cos(np.asarray(chi, dtype=float)), np.sin(np.asarray(chi, dtype=float))
    zero, one = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)], axis=-2)


def _cross_z(rate: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(rate z_hat) x r for rate (K,) and r (K, N, 3): [-rate r_y, rate r_x, 0]."""
    w = rate[:, None]
    return np.stack([-w * r[..., 1], w * r[..., 0], np.zeros_like(r[..., 0])], axis=-1)


def slot_states(
    leader_position: np.ndarray,
    leader_velocity: np.ndarray,
    leader_acceleration: np.ndarray,
    course: np.ndarray,
    course_rate: np.ndarray,
    course_acceleration: np.ndarray,
    slots: np.ndarray,
    rotating: bool = True,
) -> SlotStates:
    """p_i*, v_i*, a_i* of every slot at every time (module docstring).

    Args:
        leader_position: p_L [m], (K, 3).
        leader_velocity: v_L [m/s], (K, 3).
        leader_acceleration: a_L [m/s^2], (K, 3).
        course: chi_L [rad], (K,).
        course_rate: chi_L' [rad/s], (K,) (omega_L = chi_L' z_hat).
        course_acceleration: chi_L'' [rad/s^2], (K,) (nonzero in a roll-in or roll-out).
        slots: d_i in the leader's frame [m], (N, 3): ahead, left, up.
        rotating: False = inertial slots (d_i in the inertial frame, the frame does not turn).

    Returns:
        :class:`SlotStates`, each (K, N, 3).
    """
    p_l = np.asarray(leader_position, dtype=float)
    v_l = np.asarray(leader_velocity, dtype=float)
    a_l = np.asarray(leader_acceleration, dtype=float)
    d = np.asarray(slots, dtype=float)
    if p_l.ndim != 2 or p_l.shape[1] != 3 or v_l.shape != p_l.shape or a_l.shape != p_l.shape:
        raise ValueError(f"leader position, velocity and acceleration must be (K, 3), not {p_l.shape}")
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"slots must be (N, 3), not {d.shape}")
    k = p_l.shape[0]
    chi, rate, accel = (
        np.broadcast_to(np.asarray(x, dtype=float), (k,)) for x in (course, course_rate, course_acceleration)
    )
    if not rotating:
        offset = np.broadcast_to(d[None, :, :], (k, *d.shape))
        return SlotStates(p_l[:, None, :] + offset, v_l[:, None, :] + 0.0 * offset, a_l[:, None, :] + 0.0 * offset)
    r = np.einsum("kab,nb->kna", rotation_about_vertical(chi), d)  # R(chi_L) d_i
    omega_r = _cross_z(rate, r)
    position = p_l[:, None, :] + r
    velocity = v_l[:, None, :] + omega_r
    acceleration = a_l[:, None, :] + _cross_z(accel, r) + _cross_z(rate, omega_r)
    return SlotStates(position, velocity, acceleration)


def coordinated_bank(velocity: np.ndarray, acceleration: np.ndarray, g: float = GRAVITY) -> np.ndarray:
    """The bank phi [rad] of a coordinated turn flying this velocity and acceleration, positive right wing down.

    tan(phi) = -V a_n / (V_h g), a_n = (v_x a_y - v_y a_x) / V_h the horizontal acceleration normal to the track
    (positive to the left): with chi' = a_n / V_h this is the coordinated turn's tan(phi) = -V chi' / g, exact where
    the flight-path angle is constant (a level turn: tan(phi) = omega V / g).  Shapes (..., 3) -> (...).
    """
    v = np.asarray(velocity, dtype=float)
    a = np.asarray(acceleration, dtype=float)
    v_h = np.hypot(v[..., 0], v[..., 1])
    speed = np.linalg.norm(v, axis=-1)
    normal = (v[..., 0] * a[..., 1] - v[..., 1] * a[..., 0]) / v_h
    return np.arctan(-speed * normal / (v_h * g))
