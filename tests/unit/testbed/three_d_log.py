"""A synthetic log of a 3-D flight (no 3-D flight exists yet): every column of docs/log-format.md's 2-D log, then
the 3-D columns of docs/log-format.md ("A 3-D flight") in their order, from closed forms.

The leader flies a level left circle of radius :data:`RADIUS_M` at :data:`SPEED_MPS` from (0, 0, 100) on course 0
(docs/three-d.md: a left turn has chi' = V / R > 0, its centre on the +y side at (0, R), phi_L = -atan(V^2 / (g R))).
Follower i holds slot :data:`SLOTS_M` [i] in the leader's rotating frame with an error e_i(t) = e0_i exp(-t / 4)
(inertial x, y, z [m]); its course and bank are the slot's (the slot's velocity v_L + omega x R(chi_L) d and its
coordinated bank) plus small terms, so that the figures have something to show.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from testbed.files.log_csv import COLUMNS

RADIUS_M = 250.0
SPEED_MPS = 30.0
G = 9.80665
SLOTS_M = np.array([[-10.0, 10.0, 0.0], [-10.0, -10.0, 0.0], [-20.0, 0.0, 2.0], [-20.0, 20.0, -2.0]])
E0_M = np.array([[3.0, -4.0, 1.0], [-2.0, 3.0, -1.0], [4.0, 2.0, 0.5], [-3.0, -2.0, 1.5]])
COLUMNS_3D = (
    "y", "chi", "phi", "p", "r", "beta", "aileron_rad", "rudder_rad",
    "slot_y",
    "leader_y", "leader_chi", "leader_phi", "segment", "segment_kind",
    "e_y", "e_slot",
    "y_des", "chi_slot", "e_along", "e_cross", "cross_bound", "chi_cmd", "bank_cmd_rad",
)  # fmt: skip
"""The 3-D columns (docs/log-format.md), in their order, after the 2-D ones."""


def rot(chi: np.ndarray) -> np.ndarray:
    """R(chi) about z, (K,) -> (K, 3, 3)."""
    c, s = np.cos(chi), np.sin(chi)
    z, o = np.zeros_like(chi), np.ones_like(chi)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def leader(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(position (K, 3) [m], course (K,) [rad], bank [rad], course rate [rad/s]) of the leader's left circle."""
    w = SPEED_MPS / RADIUS_M
    chi = w * t
    pos = np.column_stack([RADIUS_M * np.sin(chi), RADIUS_M * (1 - np.cos(chi)), np.full_like(t, 100.0)])
    return pos, chi, -math.atan(SPEED_MPS * w / G), w


def synthetic_3d_log(n: int = 4, duration: float = 30.0, dt: float = 0.1, plant: str = "simplified") -> pd.DataFrame:
    """The log (module docstring): (T n) rows, columns :data:`testbed.files.log_csv.COLUMNS` + :data:`COLUMNS_3D`;
    ``plant="simplified"`` leaves aileron_rad and rudder_rad NaN (no surfaces), ``"jsbsim"`` fills them."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    lp, lchi, lphi, w = leader(t)
    R = rot(lchi)
    parts = []
    for i in range(n):
        d = SLOTS_M[i % len(SLOTS_M)] + np.array([-25.0 * (i // len(SLOTS_M)), 0.0, 0.0])
        slot = lp + R @ d  # (K, 3) the true moving slot
        v_slot = SPEED_MPS * np.column_stack([np.cos(lchi), np.sin(lchi), np.zeros_like(t)]) + np.cross(
            np.array([0.0, 0.0, w]), R @ d
        )
        chi_slot = np.unwrap(np.arctan2(v_slot[:, 1], v_slot[:, 0]))
        V_slot = np.hypot(v_slot[:, 0], v_slot[:, 1])
        e = E0_M[i % len(E0_M)][None, :] * np.exp(-t / 4.0)[:, None]
        pos = slot + e
        tangent = np.column_stack([np.cos(chi_slot), np.sin(chi_slot)])
        e_along = np.sum(e[:, :2] * tangent, axis=1)
        e_cross = e[:, 1] * tangent[:, 0] - e[:, 0] * tangent[:, 1]  # along the track's left normal
        phi_slot = -np.arctan(V_slot * w / G)
        phi = phi_slot + 0.15 * np.exp(-t / 2.0) * np.sin(1.5 * t + i)
        chi = chi_slot + 0.02 * np.exp(-t / 3.0) * np.cos(t + i)
        cols = {c: np.zeros_like(t) for c in COLUMNS}
        cols.update(
            t=t,
            uav=i + 1,
            slot=i + 1,
            x=pos[:, 0],
            z=pos[:, 2],
            V=V_slot + 0.1 * e_along,
            gamma=0.01 * np.exp(-t),
            alpha=np.full_like(t, 0.045),
            q=np.zeros_like(t),
            thrust_n=np.full_like(t, 14.2),
            elevator_rad=np.full_like(t, -0.07),
            thrust_cmd_n=np.full_like(t, 14.3),
            elevator_cmd_rad=np.full_like(t, -0.07),
            thrust_desired_n=np.full_like(t, 14.3),
            elevator_desired_rad=np.full_like(t, -0.07),
            leader_x=lp[:, 0],
            leader_z=lp[:, 2],
            leader_x_est=lp[:, 0],
            leader_z_est=lp[:, 2],
            leader_vx_est=SPEED_MPS * np.cos(lchi),
            leader_vz_est=np.zeros_like(t),
            x_des=slot[:, 0],
            z_des=slot[:, 2],
            e_x=e[:, 0],
            e_z=e[:, 2],
            slot_x=d[0],
            slot_z=d[2],
            b_x=E0_M[i % len(E0_M)][0],
            b_z=E0_M[i % len(E0_M)][2],
            c=1.0,
            V_cmd=V_slot,
            e_V=0.1 * e_along,
            l=0.3 * e[:, 2],
            l_bound=0.5 * (4.0 * np.exp(-t / 3.0) + 1.0),
        )
        bound = 8.0 * np.exp(-t / 5.0) + 2.0
        jsb = plant != "simplified"
        lateral = {
            "y": pos[:, 1], "chi": chi, "phi": phi, "p": np.gradient(phi, t), "r": np.full_like(t, -w),
            "beta": np.zeros_like(t) if plant == "simplified" else 0.002 * np.sin(t),
            "aileron_rad": 0.4 * np.exp(-t / 2) * np.sin(2 * t + i) if jsb else np.full_like(t, np.nan),
            "rudder_rad": 0.05 * np.exp(-t / 2) * np.cos(t) if jsb else np.full_like(t, np.nan),
            "slot_y": d[1], "leader_y": lp[:, 1], "leader_chi": lchi, "leader_phi": np.full_like(t, lphi),
            "segment": np.zeros_like(t), "segment_kind": np.ones_like(t), "e_y": e[:, 1],
            "e_slot": np.linalg.norm(e, axis=1), "y_des": slot[:, 1], "chi_slot": chi_slot, "e_along": e_along,
            "e_cross": e_cross, "cross_bound": bound, "chi_cmd": chi_slot - 0.05 * e_cross,
            "bank_cmd_rad": np.clip(phi + 0.05 * np.sin(3 * t), -math.radians(35), math.radians(35)),
        }  # fmt: skip
        cols.update(lateral)
        parts.append(pd.DataFrame({c: np.broadcast_to(np.asarray(cols[c], dtype=float), t.shape) for c in cols}))
    log = pd.concat(parts, ignore_index=True).sort_values(["t", "uav"], kind="stable", ignore_index=True)
    log["uav"] = log["uav"].astype(int)
    log["slot"] = log["slot"].astype(int)
    return log[list(COLUMNS) + list(COLUMNS_3D)]
