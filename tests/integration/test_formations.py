"""Formations beyond Table 1 fly and keep the paper's promises (the whole set: `formation suite`).

Two flights of `testbed/studies/formation_set.py`, each against the promises `testbed.studies.suite.keeps_promises`
checks (no
collision, PPC and region held, converged to 0.5 m, final error <= 0.2 m, inputs inside their limits):

* a lane formation (a 3 x 4 grid from the same grid 25 m back), which only synchronised timing flies:
  with free timing the paths overlap and the paper's regions do not exist;
* the leader at 38 m/s on JSBSim, which the pitch loop flies only with the elevator system's bandwidth
  raised at speed (rule 7 of `testbed/plan/derived_defaults.py`): with k38 = 20 it stalled at 2.0 s.
"""

from __future__ import annotations

import dataclasses

import pytest

from testbed.flight.run import run_scenario
from testbed.plan.flight_plan import plan_flight
from testbed.studies.formation_set import formation_set
from testbed.studies.suite import keeps_promises


def _formation(name: str):
    return plan_flight({s.name: s for s in formation_set()}[name]).scenario


def _broken(scenario, plant: str) -> list[str]:
    summary = run_scenario(scenario, plant=plant).summary
    lim = scenario.limits
    return keeps_promises(summary, (lim.thrust_min_n, lim.thrust_max_n, lim.elevator_max_rad))


def test_a_grid_of_lanes_flies_synchronised_and_keeps_every_promise():
    grid = _formation("grid_three_by_four")
    assert grid.controller.path_timing.mode == "synchronised"
    assert _broken(grid, "simplified") == []


@pytest.mark.slow
def test_a_leader_at_38_mps_flies_on_jsbsim_with_the_derived_elevator_bandwidth():
    fast = _formation("leader_38")
    k38 = fast.controller.flight_path.elevator.k38
    assert k38 == pytest.approx(20.0 * (38.0 / 30.0) ** 3, rel=1e-12)
    assert _broken(fast, "jsbsim") == []
    # the same flight with the elevator system tuned at 30 m/s leaves the envelope: the rule is what flies it
    elevator = dataclasses.replace(fast.controller.flight_path.elevator, k38=20.0)
    controller = dataclasses.replace(  # every other derived number kept as resolved
        fast.controller,
        flight_path=dataclasses.replace(fast.controller.flight_path, elevator=elevator),
        derived_bounds=False,
    )
    assert "diverged" in _broken(dataclasses.replace(fast, controller=controller), "jsbsim")
