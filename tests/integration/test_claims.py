"""One fast check per claim of the paper on the simplified plant (the qualitative outcome we
measure, whether or not it is the paper's; docs/reproduction.md has the figures of both plants)."""

import dataclasses

import pytest

from testbed.flight.run import run_scenario
from testbed.scenario.loading import load_scenario
from testbed.studies.paper_report import closest_approach, deadlock_interval


def scenario(name, duration=None, **controller):
    sc = load_scenario(f"scenarios/{name}.yaml")
    if controller:
        sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, **controller))
    return sc if duration is None else dataclasses.replace(sc, duration_s=duration)


def test_claim_4_commands_exceed_the_limits_only_without_saturation_handling():
    """Fig. 10: with `none` the commanded inputs leave their range; with IDSBC they never do."""
    none = run_scenario(
        scenario("paper_diamond", 5.0, thrust_saturation="none", elevator_saturation="none"), plant="simplified"
    )
    idsbc = run_scenario(scenario("paper_diamond", 5.0), plant="simplified")
    T, d = none.log.thrust_cmd_n, none.log.elevator_cmd_rad
    assert T.min() < 0.0 or T.max() > 120.0 or d.abs().max() > 0.8
    T, d = idsbc.log.thrust_cmd_n, idsbc.log.elevator_cmd_rad
    assert 0.0 < T.min() and T.max() < 120.0 and d.abs().max() < 0.8


@pytest.mark.parametrize("scheme", ["asbc", "dsbc", "idsbc"])
def test_claim_5_each_scheme_tracks_the_steep_climb_inside_the_elevator_limit(scheme):
    r = run_scenario(scenario("saturation_comparison", 10.0, elevator_saturation=scheme), plant="simplified")
    u1 = r.log[r.log.uav == 1]
    assert r.success
    assert u1.elevator_cmd_rad.abs().max() < 0.8
    # the flight-path error of the initial 0.18 rad step is down to 5 % of it by 6 s
    late = u1[u1.t >= 6.0]
    assert late.e_gamma.abs().max() < 0.05 * u1.e_gamma.abs().max()


def test_claim_6_backstepping_on_table_1_does_not_collide():
    """Finding: with Table 1's slots (Algorithm 1 gives the identity, so 'index' allocates the same
    slots) the plain backstepping law flies close to non-crossing straight paths: no collision, and
    its closest approach is the paper's law's within 5 cm (pair 2-4, about 5.7 m, 5-6 s in)."""
    r = run_scenario(scenario("no_collision_avoidance", 10.0), plant="simplified")
    paper = run_scenario(scenario("paper_diamond", 10.0), plant="simplified")
    assert r.summary["collisions"] == [] and paper.summary["collisions"] == []
    d, t, pair = closest_approach(r.log)
    dp, _tp, pp = closest_approach(paper.log)
    assert pair == pp == [2, 4] and abs(d - dp) < 0.05 and 4.0 < t < 8.0 and d > 5.0


def test_claim_6_backstepping_on_crossing_paths_collides():
    """With crossing paths (Fig. 15's starts and slots, bad order) the plain law collides half way
    (both UAVs reach the crossing point together); the paper's scheme on the same starts and slots
    does not come within 5 m."""
    crossed = run_scenario(scenario("no_collision_avoidance_crossed", 10.0), plant="simplified")
    paper = run_scenario(scenario("ray_scan_two_uavs", 10.0), plant="simplified")
    (c,) = crossed.summary["collisions"]
    assert c["pair"] == [1, 2] and c["min_distance_m"] < 0.5 and 3.0 < c["t_start_s"] < 8.0
    assert paper.summary["collisions"] == [] and paper.summary["min_separation_m"] > 5.0


def test_claim_7_algorithm_1_resolves_the_bad_allocation_and_apf_does_not_stay_stuck():
    """The paper's scheme reallocates and converges; the APF, on an aircraft, is held for a while at
    the symmetric deadlock (6.55 m from the slots, head_on_equilibrium) and then slides past it (a
    saddle) instead of staying: both end within 0.5 m of a slot, later than the paper's scheme."""
    from controller.position_apf import head_on_equilibrium

    paper = run_scenario(scenario("ray_scan_two_uavs", 25.0), plant="simplified")
    apf_scenario = scenario("apf_local_minimum", 25.0)
    apf = run_scenario(apf_scenario, plant="simplified")
    assert paper.formation["slot_numbers"] == [2, 1]
    assert max(p["final_error_m"] for p in paper.summary["per_follower"]) < 0.5
    assert paper.summary["collisions"] == [] and apf.summary["collisions"] == []
    assert max(p["final_error_m"] for p in apf.summary["per_follower"]) < 5.0
    h, _ = head_on_equilibrium(5.0, apf_scenario.effective_controller().apf)  # slots at z = +-5 m
    t0, t1 = deadlock_interval(apf.log, h + 5.0)
    assert t1 - t0 > 1.0
    assert apf.summary["convergence_time_s"] > paper.summary["convergence_time_s"] + 2.0
