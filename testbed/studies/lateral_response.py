"""Lateral steps from trim on the lateral plants: a bank step and a course step, JSBSim against the simplified model.

Each plant is built lateral (``make_plant(..., lateral=True)``), starts from its own straight trim, wings level on
course 0, and holds its trim thrust and elevator throughout (open loop in the longitudinal axes, as the
longitudinal responses of :mod:`testbed.studies.plant_response`: so a banked aircraft sinks and speeds up a little,
both plants alike).  From t = 1 s (:data:`~testbed.studies.plant_response.INPUT_START_S`):

- ``bank-step``: the bank command phi_c = A [rad] (+ right wing down), held; the response is phi;
- ``course-step``: the course command chi_c = chi(0) + A [rad] (+ counter-clockwise, a left turn), flown by a
  proportional course hold written here, phi_c = clip(-k_chi (chi_c - chi), +-phi_max) with k_chi =
  :data:`COURSE_GAIN` = 1 rad/rad and phi_max the 35 deg bank limit (the minus: a right bank decreases chi,
  docs/three-d.md).  Small banks: chi' = -g tan(phi) / V ~ (g k_chi / V) (chi_c - chi), a first-order loop of
  time constant V / (g k_chi) = 3.1 s at 30 m/s (0.33 rad/s: B&M's bandwidth separation, ch. 6, from the
  simplified roll loop's 3.3 rad/s), no steady error (chi integrates the bank); the response is chi - chi(0).

Each response is measured against the step (:func:`step_metrics`): the 10-90 % rise time, the overshoot, the
settling time into +-5 % of the step for good, and the steady error (the step minus the mean response over the
last second).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from fdm_bridge import InitialConditions, RealismOptions, make_plant
from fdm_bridge.plant import STATE_3D_FIELDS
from fdm_bridge.simplified_3d import DEFAULT_BANK_LIMIT_RAD
from testbed.studies.response_plots import plot_plant_panels

__all__ = [
    "LATERAL_INPUTS",
    "COURSE_GAIN",
    "LATERAL_COLUMNS",
    "StepMetrics",
    "step_metrics",
    "bank_command",
    "fly_lateral_response",
    "lateral_step_metrics",
]

LATERAL_INPUTS = ("bank-step", "course-step")
COURSE_GAIN = 1.0
"""k_chi [rad of bank per rad of course error] of the study's course hold (module docstring)."""
SETTLING_BAND = 0.05  #: the settling band, a fraction of the step
STEADY_WINDOW_S = 1.0  #: the steady error is the mean over the last this many seconds
LATERAL_COLUMNS = ("bank_cmd_rad",)
"""The lateral flight's command column after the longitudinal ones (thrust_cmd_n, elevator_cmd_rad)."""


@dataclass(frozen=True)
class StepMetrics:
    """One step response against its step A (module docstring); times from the step [s], overshoot in % of A,
    the steady error in the response's unit (A minus the response's mean over the last second).  None: never
    reached (a rise that does not reach 90 %, a response that does not settle before the end)."""

    rise_s: float | None
    overshoot_pct: float
    settling_s: float | None
    steady_error: float

    def as_dict(self) -> dict:
        return asdict(self)


def step_metrics(t: np.ndarray, y: np.ndarray, step: float, t_step: float) -> StepMetrics:
    """The metrics of the response y (K,) sampled at t (K,) [s] to a step of size ``step`` at ``t_step`` [s] (y
    measured from its value before the step)."""
    after = t >= t_step
    ta, ya = t[after] - t_step, y[after] / step
    lo, hi = np.flatnonzero(ya >= 0.1), np.flatnonzero(ya >= 0.9)
    rise = float(ta[hi[0]] - ta[lo[0]]) if len(hi) else None
    outside = np.flatnonzero(np.abs(ya - 1.0) > SETTLING_BAND)
    if len(outside) and outside[-1] == ya.size - 1:
        settling = None
    else:
        settling = float(ta[outside[-1] + 1]) if len(outside) else 0.0
    late = t >= t[-1] - STEADY_WINDOW_S
    return StepMetrics(
        rise_s=rise,
        overshoot_pct=max(0.0, float(ya.max()) - 1.0) * 100.0,
        settling_s=settling,
        steady_error=float(step - y[late].mean()),
    )


def bank_command(kind: str, amplitude: float, t_s: float, chi: float, chi0: float, t_step: float) -> float:
    """phi_c [rad] at t_s [s] for the course ``chi`` [rad] now (``chi0`` the course at the start): 0 before the
    step; the step itself (``bank-step``) or the course hold's clip(-k_chi (chi0 + A - chi), +-35 deg)."""
    if t_s < t_step:
        return 0.0
    if kind == "bank-step":
        return amplitude
    limit = DEFAULT_BANK_LIMIT_RAD
    return min(limit, max(-limit, -COURSE_GAIN * (chi0 + amplitude - chi)))


def fly_lateral_response(
    kind: str,
    amplitude: float,
    plant: str,
    *,
    airspeed_mps: float,
    altitude_m: float,
    gamma_rad: float,
    duration_s: float,
    rates,
    t_step: float,
    realism: RealismOptions | None = None,
) -> pd.DataFrame:
    """Fly one lateral plant (module docstring); one row per control tick (t = 0 included): t, the 16 rows of
    STATE_3D_FIELDS and the commands (thrust_cmd_n, elevator_cmd_rad, bank_cmd_rad) held from that tick on."""
    p = make_plant(plant, 1, altitude_m, rates, realism, lateral=True)
    chi_row = STATE_3D_FIELDS.index("chi")
    try:
        trim = p.reset(
            InitialConditions(x=np.zeros(1), z=np.zeros(1), V=np.array([airspeed_mps]), gamma=np.array([gamma_rad]))
        )
        n_ticks = int(round(duration_s * rates.control_rate_hz))
        dt = rates.control_dt_s
        out = np.empty((len(STATE_3D_FIELDS), 1))
        p.read_state(out)
        chi0 = float(out[chi_row, 0])
        thrust, elevator = trim.thrust_n.copy(), trim.elevator_rad.copy()
        rows = []
        for k in range(n_ticks + 1):
            bank = bank_command(kind, amplitude, k * dt, float(out[chi_row, 0]), chi0, t_step)
            rows.append((k * dt, *out[:, 0].tolist(), float(thrust[0]), float(elevator[0]), bank))
            if k == n_ticks:
                break
            p.advance(thrust, elevator, np.array([bank]))
            p.read_state(out)
    finally:
        p.close()
    df = pd.DataFrame(rows, columns=["t", *STATE_3D_FIELDS, "thrust_cmd_n", "elevator_cmd_rad", *LATERAL_COLUMNS])
    df.insert(1, "plant", plant)
    return df


def lateral_step_metrics(log: pd.DataFrame, kind: str, amplitude: float, t_step: float) -> StepMetrics:
    """The metrics of one plant's lateral log (:func:`fly_lateral_response`): phi for a bank step, chi - chi(0)
    for a course step."""
    t = log.t.to_numpy()
    y = log.phi.to_numpy() if kind == "bank-step" else log.chi.to_numpy() - float(log.chi.iloc[0])
    return step_metrics(t, y, amplitude, t_step)


def plot_lateral_response(log: pd.DataFrame, path, title: str) -> None:
    """The lateral panels (bank and its command, course, p, r, sideslip, y, the surfaces, height) per plant."""
    panels = (
        ("phi", "phi [rad]"),
        ("chi", "chi [rad]"),
        ("p", "p [rad/s]"),
        ("r", "r [rad/s]"),
        ("beta", "beta [rad]"),
        ("y", "y [m]"),
        ("aileron_rad", "aileron, rudder [rad]"),
        ("z", "z [m]"),
    )
    overlays = {"phi": (("bank_cmd_rad", ":", "command"),), "aileron_rad": (("rudder_rad", "-.", "rudder"),)}
    plot_plant_panels(log, panels, path, title, overlays, legends=("phi", "aileron_rad"))
