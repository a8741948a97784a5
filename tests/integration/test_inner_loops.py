"""The inner loops alone, on both plants (JSBSim with its default realism: servo, lag, stall):
steps of +-3 m/s in V_bar and +-0.1 rad in gamma_bar from trim at 30 m/s settle, inputs inside
their limits.  Settling: into +-5 % of the step for good."""

import pytest

from testbed.studies.inner_loop_step import inner_loop_step

CASES = [(3.0, 0.0), (-3.0, 0.0), (0.0, 0.1), (0.0, -0.1)]


@pytest.mark.parametrize("plant", ["simplified", "jsbsim"])
@pytest.mark.parametrize("dV, dgamma", CASES)
def test_inner_loop_step_settles_inside_the_limits(plant, dV, dgamma):
    r = inner_loop_step(plant, dV, dgamma, duration_s=12.0)
    print(
        f"{plant} dV={dV} dgamma={dgamma}: settle {r.settle_time_s} s, overshoot {r.overshoot_pct:.1f} %, "
        f"T {r.thrust_range_n}, elevator {r.elevator_range_rad}"
    )
    # Measured: gamma steps settle in 0.9 s (overshoot 12-20 %), +3 m/s in 0.6-0.9 s, -3 m/s in
    # about 4 s (drag alone decelerates the aircraft, ~1 m/s^2).  Asked: settled within 8 s,
    # at most 50 % overshoot, final error within 1 % of the step.
    assert r.settle_time_s is not None and r.settle_time_s < 8.0
    assert r.overshoot_pct < 50.0
    assert abs(r.final_error) < 0.01 * abs(dV or dgamma)
    assert 0.0 < r.thrust_range_n[0] and r.thrust_range_n[1] < 120.0
    assert -0.8 < r.elevator_range_rad[0] and r.elevator_range_rad[1] < 0.8
