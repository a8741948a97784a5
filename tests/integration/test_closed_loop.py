"""The whole controller flying the scenarios: the figures the controller and the runner are held to.

Each scenario is flown once per plant (module-scoped fixtures) and several tests read the result.
Asked of every formation on every plant: no NaN (the flight is not cut short), min separation
>= 1 m, no follower leaves its region (exact distance, 1 mm tolerance for round-off at t = 0),
|l_i| inside its envelope, thrust in (0, 120) N and elevator in (-0.8, 0.8) rad, every follower
within 0.5 m of its slot from t = 20 s on, and final_position_error_m <= 0.2 m.
"""

import numpy as np
import pytest

from testbed.flight.run import run_scenario

SCENARIOS = ["paper_diamond", "v_six", "climbing_line"]


def _fly(name, plant):
    return run_scenario(f"scenarios/{name}.yaml", plant=plant)


@pytest.fixture(scope="module", params=SCENARIOS)
def simplified_run(request):
    return request.param, _fly(request.param, "simplified")


@pytest.fixture(scope="module", params=SCENARIOS)
def jsbsim_run(request):
    return request.param, _fly(request.param, "jsbsim")


def check_figures(name, result):
    s = result.summary
    print(
        name,
        s["plant"],
        {
            k: s[k]
            for k in (
                "min_separation_m",
                "convergence_time_s",
                "final_position_error_m",
                "thrust_max_n",
                "thrust_peak_time_s",
                "elevator_min_rad",
                "elevator_max_rad",
                "ppc_margin_min",
                "region_excess_max_m",
                "wall_time_s",
            )
        },
    )
    assert result.success, result.message
    assert not s["diverged"]
    assert s["min_separation_m"] >= 1.0 and s["collisions"] == []
    assert not s["region_violation"] and not s["ppc_violation"]
    assert 0.0 < s["thrust_min_n"] and s["thrust_max_n"] < 120.0
    assert -0.8 < s["elevator_min_rad"] and s["elevator_max_rad"] < 0.8
    log = result.log
    late = log[log.t >= 20.0]
    assert np.hypot(late.e_x, late.e_z).max() < 0.5
    assert s["final_position_error_m"] <= 0.2
    assert np.all(np.isfinite(log[["x", "z", "V", "gamma", "alpha", "q"]].to_numpy()))
    if name == "paper_diamond":
        # The paper: "T nearly reaches the limit at the beginning".  Measured: 105 N at 0.20 s
        # (simplified), 113 N at 0.24 s (JSBSim).
        assert s["thrust_max_n"] > 90.0 and s["thrust_peak_time_s"] < 2.0


def test_simplified_plant_meets_the_figures(simplified_run):
    check_figures(*simplified_run)


@pytest.mark.slow
def test_jsbsim_meets_the_figures(jsbsim_run):
    check_figures(*jsbsim_run)
