"""Open-loop responses from trim: the users' first look at JSBSim against the simplified model.

Each plant starts from its own straight-flight trim at the requested airspeed and
altitude (the two trims agree to about 1e-9 rad and 1e-8 N, see the trim tests)
and receives the same input on top of its trim inputs:

- ``doublet``: elevator +A for 0.5 s from t = 1 s, then -A for 0.5 s, then trim
  (A in rad, standard convention: + is trailing edge down, nose down first);
- ``thrust-step``: thrust + A newtons from t = 1 s on;
- ``bank-step``, ``course-step``: the lateral steps on the lateral plants (:mod:`testbed.studies.lateral_response`:
  a bank command of A rad, or a course change of A rad flown by a proportional course hold), each measured by its
  rise time, overshoot, settling time and steady error (``summary["steps"]``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from controller.errors import ConfigError
from fdm_bridge import InitialConditions, PlantRates, RealismOptions, make_plant
from fdm_bridge.simplified_3d import DEFAULT_BANK_LIMIT_RAD
from testbed.studies.lateral_response import (
    LATERAL_INPUTS,
    fly_lateral_response,
    lateral_step_metrics,
    plot_lateral_response,
)
from testbed.studies.response_plots import plot_plant_panels

LONGITUDINAL_INPUTS = ("doublet", "thrust-step")
INPUTS = LONGITUDINAL_INPUTS + LATERAL_INPUTS
LATERAL_STATES = ("y", "chi", "phi", "p", "r", "beta")
STATES = ("x", "z", "V", "gamma", "alpha", "q", "thrust_n", "elevator_rad")
INPUT_START_S = 1.0
DOUBLET_HALF_S = 0.5


@dataclass(frozen=True)
class ResponseSpec:
    """What to fly: input kind and amplitude, trim point, duration and rates."""

    input: str = "doublet"
    amplitude: float = 0.05
    airspeed_mps: float = 30.0
    altitude_m: float = 300.0
    gamma_rad: float = 0.0
    duration_s: float = 10.0
    rates: PlantRates = PlantRates()

    def __post_init__(self) -> None:
        if self.input not in INPUTS:
            raise ConfigError(f"input = {self.input!r}: must be one of {', '.join(INPUTS)}")
        from fdm_bridge import load_airframe

        airframe = load_airframe()
        limit, unit, what = {
            "thrust-step": (airframe.thrust_max_n, "N", "the airframe's input range"),
            "doublet": (airframe.elevator_limit_rad, "rad", "the airframe's input range"),
            "bank-step": (DEFAULT_BANK_LIMIT_RAD, "rad", "the bank limit, 35 deg"),
            "course-step": (np.pi, "rad", "half a turn"),
        }[self.input]
        nonzero = self.input in LATERAL_INPUTS  # a lateral step of 0 has no rise, overshoot or settling
        if not (
            np.isfinite(self.amplitude) and abs(self.amplitude) <= limit and (abs(self.amplitude) > 0 or not nonzero)
        ):
            raise ConfigError(
                f"amplitude = {self.amplitude!r}: a {self.input} of at most {limit:g} {unit} either way ({what})"
                + (", not 0" if nonzero else "")
            )
        if self.input in LATERAL_INPUTS and self.duration_s <= INPUT_START_S + 1.0:
            raise ConfigError(
                f"duration = {self.duration_s!r} s: a {self.input} needs more than {INPUT_START_S + 1.0:g} s "
                "(the step at 1 s, the steady error over the last second)"
            )
        if not (np.isfinite(self.duration_s) and 0.0 < self.duration_s <= 3600.0):
            raise ConfigError(f"duration = {self.duration_s!r} s: must be in (0, 3600]")


def input_offsets(spec: ResponseSpec, t_s: float) -> tuple[float, float]:
    """(thrust offset [N], elevator offset [rad]) applied on top of the trim at time t_s."""
    if spec.input == "thrust-step":
        return (spec.amplitude if t_s >= INPUT_START_S else 0.0), 0.0
    if INPUT_START_S <= t_s < INPUT_START_S + DOUBLET_HALF_S:
        return 0.0, spec.amplitude
    if INPUT_START_S + DOUBLET_HALF_S <= t_s < INPUT_START_S + 2 * DOUBLET_HALF_S:
        return 0.0, -spec.amplitude
    return 0.0, 0.0


def fly_response(spec: ResponseSpec, plant: str, realism: RealismOptions | None = None) -> pd.DataFrame:
    """Fly one plant open loop; one row per control tick (t = 0 included).  A lateral input flies the lateral
    plant (:func:`testbed.studies.lateral_response.fly_lateral_response`: its rows have the lateral columns too)."""
    if spec.input in LATERAL_INPUTS:
        return fly_lateral_response(
            spec.input,
            spec.amplitude,
            plant,
            airspeed_mps=spec.airspeed_mps,
            altitude_m=spec.altitude_m,
            gamma_rad=spec.gamma_rad,
            duration_s=spec.duration_s,
            rates=spec.rates,
            t_step=INPUT_START_S,
            realism=realism,
        )
    p = make_plant(plant, 1, spec.altitude_m, spec.rates, realism)
    try:
        start = InitialConditions(
            x=np.array([0.0]), z=np.array([0.0]), V=np.array([spec.airspeed_mps]), gamma=np.array([spec.gamma_rad])
        )
        trim = p.reset(start)
        n_ticks = int(round(spec.duration_s * spec.rates.control_rate_hz))
        dt = spec.rates.control_dt_s
        rows = []
        s = p.state()
        thrust_cmd, elevator_cmd = trim.thrust_n[0], trim.elevator_rad[0]
        for k in range(n_ticks + 1):
            rows.append((s.t_s, *(float(getattr(s, name)[0]) for name in STATES), thrust_cmd, elevator_cmd))
            if k == n_ticks:
                break
            d_thrust, d_elevator = input_offsets(spec, k * dt)
            thrust_cmd = trim.thrust_n[0] + d_thrust
            elevator_cmd = trim.elevator_rad[0] + d_elevator
            s = p.step(np.array([thrust_cmd]), np.array([elevator_cmd]))
    finally:
        p.close()
    df = pd.DataFrame(rows, columns=["t", *STATES, "thrust_cmd_n", "elevator_cmd_rad"])
    df.insert(1, "plant", plant)
    return df


LONGITUDINAL_STATES = ("V", "gamma", "alpha", "q", "x", "z")  #: what compare_plants compares by default


def compare_plants(log: pd.DataFrame, states=LONGITUDINAL_STATES) -> dict:
    """Per-state RMS and max |difference| between the jsbsim and simplified rows of ``log``."""
    a = log[log.plant == "jsbsim"].reset_index(drop=True)
    b = log[log.plant == "simplified"].reset_index(drop=True)
    if len(a) != len(b) or not np.allclose(a.t.to_numpy(), b.t.to_numpy()):
        raise ConfigError("compare: the two plants' logs do not share the same time grid")
    out = {}
    for name in states:
        d = a[name].to_numpy() - b[name].to_numpy()
        out[name] = {"rms": float(np.sqrt(np.mean(d * d))), "max_abs": float(np.max(np.abs(d)))}
    return out


def plot_response(log: pd.DataFrame, path: Path, title: str) -> None:
    panels = (
        ("V", "V [m/s]"),
        ("gamma", "gamma [rad]"),
        ("alpha", "alpha [rad]"),
        ("q", "q [rad/s]"),
        ("z", "z [m]"),
        ("elevator_rad", "elevator [rad]"),
        ("thrust_n", "thrust [N]"),
    )
    plot_plant_panels(log, panels, path, title)


def run_response(spec: ResponseSpec, plants: tuple[str, ...], out_dir: Path, realism: str = "default") -> dict:
    """Fly ``plants``, write response.csv, response.png and summary.json into ``out_dir``."""
    if realism not in ("default", "on", "off"):
        raise ConfigError(f"realism = {realism!r}: must be default, on or off")
    options = {"default": None, "on": RealismOptions(), "off": RealismOptions.off()}[realism]
    out_dir.mkdir(parents=True, exist_ok=True)
    log = pd.concat([fly_response(spec, p, options) for p in plants], ignore_index=True)
    log.to_csv(out_dir / "response.csv", index=False, float_format="%.10g")
    title = f"{spec.input} {spec.amplitude:g} at {spec.airspeed_mps:g} m/s, {spec.altitude_m:g} m (realism {realism})"
    lateral = spec.input in LATERAL_INPUTS
    (plot_lateral_response if lateral else plot_response)(log, out_dir / "response.png", title)
    summary = {
        "input": spec.input,
        "amplitude": spec.amplitude,
        "airspeed_mps": spec.airspeed_mps,
        "altitude_m": spec.altitude_m,
        "gamma_rad": spec.gamma_rad,
        "duration_s": spec.duration_s,
        "realism": realism,
        "plants": list(plants),
    }
    if lateral:
        summary["steps"] = {
            p: lateral_step_metrics(log[log.plant == p], spec.input, spec.amplitude, INPUT_START_S).as_dict()
            for p in plants
        }
    if set(plants) == {"jsbsim", "simplified"}:
        states = LONGITUDINAL_STATES + (LATERAL_STATES if lateral else ())
        summary["difference"] = compare_plants(log, states)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary
