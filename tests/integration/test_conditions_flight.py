"""The real conditions (``disturbances:``) on JSBSim, closed loop: the wind the loop computes reaches JSBSim as it
reaches the simplified plant, the turbulence is sampled where JSBSim's followers really are, and every random
stream is as reproducible on JSBSim as on the simplified plant.  Each flight is at most 5 s of simulated time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdm_bridge import load_airframe
from testbed.conditions.flight_conditions import build_conditions
from testbed.scenario.loading import load_scenario
from tests.conditions_flights import DT, TURBULENT, assert_the_seed_rule, fly_to_the_end, follower, scenario_file

STEADY_AND_GUST = """
log_rate_hz: 100.0
disturbances:
  wind:
    steady_mps: [-3.0, 0.5]
    gust: {start_s: 1.0, rise_s: 1.0, hold_s: 1.0, fall_s: 1.0, amplitude_mps: 4.0, direction_rad: 2.5}
"""
"""A steady wind with an updraft, and a 4 m/s gust from 1 s (rise, hold, fall 1 s each) between head- and
updraft: both parts of the time-only wind, nonzero in x and z."""


def fly(scenario, plant: str, **kwargs):
    return fly_to_the_end(scenario, plant, **kwargs)


def gust_closed_form(t: np.ndarray) -> np.ndarray:
    """(len(t), 2) the wind of STEADY_AND_GUST, written out from the 1-cos formula (not testbed.conditions.wind)."""
    s = np.zeros_like(t)
    rise, hold, fall = (t >= 1.0) & (t < 2.0), (t >= 2.0) & (t < 3.0), (t >= 3.0) & (t < 4.0)
    s[rise] = 0.5 * (1.0 - np.cos(math.pi * (t[rise] - 1.0)))
    s[hold] = 1.0
    s[fall] = 0.5 * (1.0 + np.cos(math.pi * (t[fall] - 3.0)))
    return np.column_stack([-3.0 + 4.0 * s * math.cos(2.5), 0.5 + 4.0 * s * math.sin(2.5)])


@pytest.mark.slow
def test_a_steady_wind_and_a_gust_reach_jsbsim_and_the_simplified_plant_alike(tmp_path):
    """STEADY_AND_GUST, 5 s closed loop on each plant, logged every tick.  The wind columns of the JSBSim
    log and the simplified log are identical (exact: a time-only wind does not depend on the plant), and
    equal to the 1-cos closed form written out here within 1e-12 m/s (rounding of t and the cosines).
    That JSBSim flew in it: its logged ground track advances by the trapezoid of V cos(gamma) + Wx over
    each period within 1e-4 m per tick (V and gamma air-relative; measured 4.5e-6 m: JSBSim's own
    integration at 200 Hz, its round Earth, and the wind's first-order hold against a trapezoid; a wind
    1 % off, 0.03 m/s, would miss by 3e-4 m), while leaving the wind out misses by |W| dt per tick (at
    least 3 cm in x, 5 mm in z)."""
    path = scenario_file(tmp_path, "steady_gust", STEADY_AND_GUST)
    jsb = fly(path, "jsbsim", duration_s=5.0).log
    simple = fly(path, "simplified", duration_s=5.0).log
    assert len(jsb) == len(simple) == 4 * 501
    for column in ("t", "uav", "wind_x", "wind_z"):
        np.testing.assert_array_equal(jsb[column].to_numpy(), simple[column].to_numpy(), err_msg=column)
    expected = gust_closed_form(jsb["t"].to_numpy())
    np.testing.assert_allclose(jsb[["wind_x", "wind_z"]].to_numpy(), expected, rtol=0.0, atol=1e-12)
    worst = 0.0
    for i in range(1, 5):
        f = follower(jsb, i)
        for pos, trig, wind in (("x", np.cos, "wind_x"), ("z", np.sin, "wind_z")):
            air = f["V"].to_numpy() * trig(f["gamma"].to_numpy())
            rate = air + f[wind].to_numpy()
            step = np.diff(f[pos].to_numpy())
            residual = np.abs(step - 0.5 * DT * (rate[1:] + rate[:-1])).max()
            worst = max(worst, residual)
            assert residual <= 1e-4, (i, pos, residual)
            missed = np.abs(step - 0.5 * DT * (air[1:] + air[:-1])).min()
            assert missed >= np.abs(f[wind]).min() * DT - 1e-4 > 0.0, (i, pos, missed)
    print(f"JSBSim ground track against V cos(gamma) + W: worst {worst:.3g} m per tick")


@pytest.mark.slow
def test_the_turbulence_reaches_jsbsim_where_its_followers_fly(tmp_path):
    """Moderate turbulence in a steady wind, 3 s closed loop on both plants, logged every tick.  Tick 0:
    both plants log the same wind within 1e-9 m/s: the same field (built twice from the seed) at the same
    starts, which JSBSim returns within 1e-9 m (measured 4.3e-10 m in z: its feet and geodetic altitude;
    the simplified plant returns them exactly), and the field's gradient on its 1 m grid is below 1 / s.
    Each plant's tick-0 wind equals the steady wind + FrozenTurbulence.velocity at its logged p(0) within
    1e-12 m/s.  Every later tick of
    the JSBSim run: the wind is the field at the point the loop predicts from JSBSim's own logged state of
    the tick before, p + (V (cos, sin) gamma + W) dt - W_s t, within 1e-12 m/s (the same operations; a few
    m/s).  The plants then part (different models), so their later winds differ: the field is sampled
    per plant, not replayed."""
    path = scenario_file(tmp_path, "turbulent", TURBULENT)
    scenario = load_scenario(path)
    jsb = fly(scenario, "jsbsim").log
    simple = fly(scenario, "simplified").log
    field = build_conditions(scenario, 300, DT, load_airframe().span_m).turbulence
    steady = np.array([-4.0, 0.5])
    j0, s0 = jsb[jsb["t"] == 0.0].sort_values("uav"), simple[simple["t"] == 0.0].sort_values("uav")
    np.testing.assert_array_equal(s0[["x", "z"]].to_numpy(), scenario.initial_positions())
    np.testing.assert_allclose(j0[["x", "z"]].to_numpy(), scenario.initial_positions(), rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(
        j0[["wind_x", "wind_z"]].to_numpy(), s0[["wind_x", "wind_z"]].to_numpy(), rtol=0.0, atol=1e-9
    )
    for start in (j0, s0):
        u0, w0 = field.velocity(start["x"].to_numpy(), start["z"].to_numpy())
        np.testing.assert_allclose(start["wind_x"], steady[0] + u0, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(start["wind_z"], steady[1] + w0, rtol=0.0, atol=1e-12)
    for i in range(1, 5):
        f = follower(jsb, i)
        t = f["t"].to_numpy()[1:]
        V, gamma = f["V"].to_numpy()[:-1], f["gamma"].to_numpy()[:-1]
        x1 = f["x"].to_numpy()[:-1] + (V * np.cos(gamma) + f["wind_x"].to_numpy()[:-1]) * DT
        z1 = f["z"].to_numpy()[:-1] + (V * np.sin(gamma) + f["wind_z"].to_numpy()[:-1]) * DT
        u, w = field.velocity(x1 - steady[0] * t, z1 - steady[1] * t)
        np.testing.assert_allclose(f["wind_x"].to_numpy()[1:], steady[0] + u, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(f["wind_z"].to_numpy()[1:], steady[1] + w, rtol=0.0, atol=1e-12)
    assert not np.array_equal(jsb["wind_x"].to_numpy(), simple["wind_x"].to_numpy())


@pytest.mark.slow
def test_jsbsim_flights_under_every_random_stream_repeat_byte_for_byte(tmp_path):
    """On JSBSim: :func:`tests.conditions_flights.assert_the_seed_rule`."""
    assert_the_seed_rule(tmp_path, "jsbsim")
