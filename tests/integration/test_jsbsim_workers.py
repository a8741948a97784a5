"""The JSBSim plant split over processes gives the single-process plant's states bit for bit.

Each follower's FGFDMExec does the same work wherever it runs, so the comparison is exact (no
tolerance): any difference would mean a follower got another's commands or state.
"""

import numpy as np
import pytest

from fdm_bridge import InitialConditions, JSBSimPlant, PlantRates
from fdm_bridge.errors import AircraftLoadError
from fdm_bridge.jsbsim_workers import ParallelJSBSimPlant, _blocks, default_workers, usable_cpus
from testbed.flight.run import run_scenario

N = 5
INITIAL = InitialConditions(
    x=np.arange(N) * -3.0, z=np.linspace(-4.0, 4.0, N), V=np.linspace(27.0, 33.0, N), gamma=np.linspace(-0.05, 0.05, N)
)


def _fly(plant, ticks=40):
    start = plant.reset(INITIAL)
    states = [plant.state()]
    for k in range(ticks):  # a different command per follower and per tick
        plant.advance(
            start.thrust_n + 5.0 * np.sin(0.3 * k + np.arange(N)),
            start.elevator_rad + 0.02 * np.cos(0.2 * k + np.arange(N)),
        )
        out = np.empty((8, N))
        plant.read_state(out)
        states.append(out)
    plant.close()
    return start, states


def _array(s):
    return (
        s
        if isinstance(s, np.ndarray)
        else np.vstack([s.x, s.z, s.V, s.gamma, s.alpha, s.q, s.thrust_n, s.elevator_rad])
    )


@pytest.mark.parametrize("workers", [2, 3])
def test_workers_reproduce_the_single_process_plant(workers):
    rates = PlantRates()
    start_1, states_1 = _fly(JSBSimPlant(N, 300.0, rates))
    start_w, states_w = _fly(ParallelJSBSimPlant(N, 300.0, rates, workers=workers))
    for a, b in zip(
        (start_1.alpha_rad, start_1.elevator_rad, start_1.thrust_n),
        (start_w.alpha_rad, start_w.elevator_rad, start_w.thrust_n),
    ):
        assert np.array_equal(a, b)
    for k, (a, b) in enumerate(zip(states_1, states_w)):
        assert np.array_equal(_array(a), _array(b)), f"tick {k}"
    assert np.ptp(_array(states_1[-1])[2]) > 1.0  # the followers did fly differently


def test_a_run_with_workers_writes_the_same_log(tmp_path):
    logs = {}
    for workers in (1, 2):
        r = run_scenario(
            "scenarios/paper_diamond.yaml",
            plant="jsbsim",
            duration_s=1.0,
            out_dir=tmp_path / str(workers),
            workers=workers,
        )
        assert r.success, r.message
        assert r.timing.get("workers", 1) == workers
        logs[workers] = (tmp_path / str(workers) / "log.csv").read_bytes()
    assert logs[1] == logs[2]


def test_a_worker_failure_is_raised_in_the_parent():
    with pytest.raises(AircraftLoadError, match="no_such_aircraft"):
        ParallelJSBSimPlant(4, 300.0, PlantRates(), aircraft="no_such_aircraft", workers=2)


def test_blocks_and_default_workers():
    assert _blocks(10, 3) == [(0, 3), (3, 7), (7, 10)]
    assert _blocks(5, 5) == [(k, k + 1) for k in range(5)]
    assert default_workers(4) == 1 and default_workers(63) == 1
    assert default_workers(64) == min(usable_cpus(), 64) and default_workers(1000) == usable_cpus()


def test_close_after_an_interrupted_step():
    """A step interrupted after the workers were woken (Ctrl-C, an error) leaves their answers in the
    pipes; close() still ends every worker and reports their memory."""
    plant = ParallelJSBSimPlant(4, 300.0, PlantRates(), workers=2)
    start = plant.reset(InitialConditions(x=np.zeros(4), z=np.arange(4.0), V=np.full(4, 30.0), gamma=np.zeros(4)))
    plant._shared[0], plant._shared[1] = start.thrust_n, start.elevator_rad
    for conn in plant._conns:  # what _advance does before it is interrupted
        conn.send_bytes(b"s")
    plant._stepping = True
    procs = list(plant._procs)
    plant.close()
    assert all(not p.is_alive() for p in procs)
    assert plant.timing["workers"] == 2 and plant.timing["worker_peak_rss_mib"] > 0.0
