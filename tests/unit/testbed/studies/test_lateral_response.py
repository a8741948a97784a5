"""The lateral steps of `formation response` (testbed.studies.lateral_response) on the simplified plant, and the
step metrics against closed forms."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from controller.errors import ConfigError
from fdm_bridge.simplified_3d import DEFAULT_ROLL_TAU_S
from testbed.studies.lateral_response import COURSE_GAIN, lateral_step_metrics, step_metrics
from testbed.studies.plant_response import INPUT_START_S, ResponseSpec, fly_response, run_response

TICK_S = 0.01  # the default control period: the metrics' times are read at ticks


def test_step_metrics_of_a_second_order_response_are_its_closed_forms():
    """y = 1 - e^(-zeta w t) (cos(w_d t) + zeta / sqrt(1 - zeta^2) sin(w_d t)), zeta = 0.5, w = 2 rad/s, sampled at
    1 ms: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 16.30 % to 0.01 % (the peak between two samples is off by
    (w_d h)^2 / 8 of the oscillation's amplitude at most), rise and settling within 2 ms of the times found by
    bisection on the closed form, steady error the closed form's mean over the last second."""
    zeta, w = 0.5, 2.0
    wd = w * math.sqrt(1 - zeta**2)

    def y(t):
        return 1 - np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))

    t = np.arange(0.0, 12.0, 1e-3)
    m = step_metrics(t + 1.0, 0.3 * y(t), 0.3, 1.0)
    assert m.overshoot_pct == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), abs=0.01)

    def first(level, lo, hi):  # bisection: y crosses level upwards once in [lo, hi]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if y(mid) < level else (lo, mid)
        return hi

    assert m.rise_s == pytest.approx(first(0.9, 0.0, 1.5) - first(0.1, 0.0, 0.5), abs=2e-3)
    # the last exit from +-5 %: the envelope e^(-zeta w t) / sqrt(1 - zeta^2) passes 0.05 near 3.1 s; found on y
    late = t[np.abs(y(t) - 1.0) > 0.05][-1]
    assert m.settling_s == pytest.approx(late, abs=2e-3)
    window = (t + 1.0) >= (t[-1] + 1.0) - 1.0  # the last second of the samples given
    assert m.steady_error == pytest.approx(0.3 * (1 - y(t[window]).mean()), abs=1e-12)


def test_a_bank_step_on_the_simplified_plant_is_its_first_order_roll_response(tmp_path):
    """phi = A (1 - e^(-t / tau)), tau = 0.3 s: rise tau ln 9 = 0.659 s and settling tau ln 20 = 0.899 s, each within
    one control tick (the crossings are read at ticks); no overshoot (the response approaches from below), no
    steady error (below 1e-9 rad: e^(-9 / 0.3) of 20 deg).  Written to the same outputs as the longitudinal steps:
    response.csv (with the lateral columns), response.png, summary.json's "steps"."""
    spec = ResponseSpec(input="bank-step", amplitude=math.radians(20.0), duration_s=10.0)
    summary = run_response(spec, ("simplified",), tmp_path)
    m = summary["steps"]["simplified"]
    tau = DEFAULT_ROLL_TAU_S
    assert m["rise_s"] == pytest.approx(tau * math.log(9.0), abs=TICK_S)
    assert m["settling_s"] == pytest.approx(tau * math.log(20.0), abs=TICK_S)
    assert m["overshoot_pct"] < 1e-9 and abs(m["steady_error"]) < 1e-9
    log = pd.read_csv(tmp_path / "response.csv")
    for col in ("y", "chi", "phi", "p", "r", "beta", "aileron_rad", "rudder_rad", "bank_cmd_rad"):
        assert col in log.columns
    assert json.loads((tmp_path / "summary.json").read_text())["steps"]["simplified"] == m
    assert (tmp_path / "response.png").stat().st_size > 10_000
    before = log[log.t < INPUT_START_S]
    assert np.all(before.phi == 0.0) and np.all(before.chi == 0.0)
    assert log.chi.iloc[-1] < 0.0 and log.y.iloc[-1] < 0.0  # a right bank turns right


def test_a_course_step_on_the_simplified_plant_settles_without_error():
    """A = 0.5 rad (a left turn: phi < 0, chi rising, y > 0), 30 s: the course hold is of type 1 (chi integrates the
    bank), so the error decays: below 0.01 rad at the end (e^(-29 / 3.06) of 0.5 rad is 4e-5 rad; the tan(phi)
    makes the loop faster, not slower); no overshoot (a first-order loop); the initial bank command is
    -k_chi A = -0.5 rad, inside the 35 deg limit, and the rise time lies between the small-bank first order's
    tau ln 9 = 6.7 s (tau = V / (g k_chi)) and the time a constant 0.5 rad bank takes, which bound the loop's speed
    from below and above."""
    spec = ResponseSpec(input="course-step", amplitude=0.5, duration_s=30.0)
    log = fly_response(spec, "simplified")
    m = lateral_step_metrics(log, "course-step", 0.5, INPUT_START_S)
    g, V = 9.7794, 30.0
    tau = V / (g * COURSE_GAIN)
    print(m)
    assert abs(m.steady_error) < 0.01 and m.overshoot_pct == 0.0
    fastest = 0.8 * 0.5 / (g * math.tan(0.5) / V)  # 10 % -> 90 % of the course at the largest bank flown
    assert fastest < m.rise_s < tau * math.log(9.0) + 2 * TICK_S
    assert log.bank_cmd_rad.min() == pytest.approx(-0.5, abs=1e-12) and log.bank_cmd_rad.max() <= 0.0
    assert log.y.iloc[-1] > 0.0


@pytest.mark.parametrize(
    ("kind", "amplitude", "text"),
    [
        (
            "bank-step",
            0.7,
            "amplitude = 0.7: a bank-step of at most 0.610865 rad either way (the bank limit, 35 deg), not 0",
        ),
        ("course-step", 0.0, "amplitude = 0.0: a course-step of at most 3.14159 rad either way (half a turn), not 0"),
    ],
)
def test_lateral_steps_refuse_what_they_cannot_fly(kind, amplitude, text):
    with pytest.raises(ConfigError) as info:
        ResponseSpec(input=kind, amplitude=amplitude)
    assert str(info.value) == text and "\n" not in str(info.value)
    with pytest.raises(ConfigError, match=r"^duration = 2.0 s: a bank-step needs more than 2 s"):
        ResponseSpec(input="bank-step", amplitude=0.1, duration_s=2.0)
