"""The inner loops alone: the velocity and flight-path-angle loops tracking a step from trim.

The controller runs the velocity loop (25)-(28) and the flight-path loop (31)-(36) on given
commands V_bar, gamma_bar, without the position law or the observer, inside the same closed loop
as every flight (:func:`testbed.flight.closed_loop.run_closed_loop`: envelope check, tick order, log
rows).  A step that leaves the envelope stops there and says so (``StepResult.divergence``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.formation_controller import ControllerParams, FormationController, LeaderBroadcast
from controller.observer import CommunicationGraph
from controller.position_error import SlotGeometry
from fdm_bridge import InitialConditions, PlantRates, RealismOptions, environment_at, load_airframe, make_plant
from testbed.files.log_csv import COLUMNS
from testbed.flight.closed_loop import EnvelopeRecord, run_closed_loop, static_records
from testbed.flight.result import Divergence
from testbed.plan.nominal import nominal_airframe
from testbed.scenario.spec import EnvelopeSpec


@dataclass(frozen=True)
class StepResult:
    """Settling (into +-``band`` of the step, for good, measured from the step) and overshoot."""

    plant: str
    speed_step_mps: float
    flight_path_step_rad: float
    settle_time_s: float | None
    overshoot_pct: float
    final_error: float
    thrust_range_n: tuple[float, float]
    elevator_range_rad: tuple[float, float]
    t: np.ndarray
    response: np.ndarray
    divergence: Divergence | None = None


def inner_loop_step(
    plant: str,
    speed_step_mps: float = 0.0,
    flight_path_step_rad: float = 0.0,
    *,
    airspeed_mps: float = 30.0,
    altitude_m: float = 300.0,
    duration_s: float = 15.0,
    step_time_s: float = 1.0,
    band: float = 0.05,
    rates: PlantRates = PlantRates(),
    realism: RealismOptions | None = None,
    params: ControllerParams = ControllerParams(),
) -> StepResult:
    """Step V_bar by ``speed_step_mps`` or gamma_bar by ``flight_path_step_rad`` at ``step_time_s``."""
    if (speed_step_mps == 0.0) == (flight_path_step_rad == 0.0):
        raise ValueError("step exactly one of speed_step_mps, flight_path_step_rad")
    p = make_plant(plant, 1, altitude_m, rates, realism)
    nominal = nominal_airframe(load_airframe(), environment_at(altitude_m))
    # The position law is not used; a geometry and graph are needed to build the object.
    ctl = FormationController(
        params,
        nominal,
        SlotGeometry(np.array([[-20.0, 0.0]]), np.array([0.5])),
        np.zeros((1, 2)),
        CommunicationGraph.from_edges(1, [1], []),
        rates.control_dt_s,
    )
    n = int(round(duration_s * rates.control_rate_hz))
    times = np.arange(n + 1) * rates.control_dt_s
    on = times >= step_time_s
    commands = np.zeros((n + 1, 2, 1))
    commands[:, 0, 0] = airspeed_mps + np.where(on, speed_step_mps, 0.0)
    commands[:, 1, 0] = np.where(on, flight_path_step_rad, 0.0)
    env = EnvelopeSpec()
    blocks: list[np.ndarray] = []
    try:
        start = p.reset(InitialConditions(x=np.zeros(1), z=np.zeros(1), V=np.array([airspeed_mps]), gamma=np.zeros(1)))
        ctl.reset(0.0, LeaderBroadcast(np.zeros(2), np.array([airspeed_mps, 0.0])), start.thrust_n, start.elevator_rad)
        outcome = run_closed_loop(
            p,
            ctl,
            n_ticks=n,
            log_every=1,
            leader_positions=np.zeros((n + 1, 2)),
            leader_velocities=np.zeros((n + 1, 2)),
            envelope=EnvelopeRecord(
                env.airspeed_min_mps,
                env.airspeed_max_mps,
                env.alpha_max_rad,
                env.gamma_max_rad,
                altitude_m,
                env.altitude_min_m,
            ),
            static=static_records(np.ones(1), np.zeros((1, 2)), np.array([[-20.0, 0.0]]), np.array([0.5])),
            write_block=lambda block: blocks.append(block.copy()),
            block_ticks=n + 1,
            inner_commands=commands,
        )
    finally:
        p.close()
    log = np.concatenate(blocks)
    col = {name: log[:, k] for k, name in enumerate(COLUMNS)}
    # Sample k: the state one period after the commands of tick k act, as a step response is read.
    t = col["t"][1:]
    y = ((col["V"] - airspeed_mps) if speed_step_mps else col["gamma"])[1:]
    thrust, elevator = col["thrust_cmd_n"][:-1], col["elevator_cmd_rad"][:-1]
    n = t.size
    step = speed_step_mps or flight_path_step_rad
    after = t >= step_time_s
    outside = np.flatnonzero(after & (np.abs(y - step) > band * abs(step)))
    settled = (
        None if (len(outside) and outside[-1] == n - 1) else ((t[outside[-1]] - step_time_s) if len(outside) else 0.0)
    )
    overshoot = max(0.0, float(np.max((y[after] - step) / step))) * 100.0
    return StepResult(
        plant=plant,
        speed_step_mps=speed_step_mps,
        flight_path_step_rad=flight_path_step_rad,
        settle_time_s=settled,
        overshoot_pct=overshoot,
        final_error=float(y[-1] - step),
        thrust_range_n=(float(thrust.min()), float(thrust.max())),
        elevator_range_rad=(float(elevator.min()), float(elevator.max())),
        t=t,
        response=y,
        divergence=outcome.divergence,
    )
