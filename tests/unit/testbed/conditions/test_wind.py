"""Winds that do not vary in space (`testbed.conditions.wind`), against the 1-cos gust's closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from testbed.conditions.wind import Gust, gust_profile, wind_at

GUST = Gust(start_s=2.0, rise_s=1.5, hold_s=3.0, fall_s=2.5, amplitude_mps=4.0, direction_rad=math.pi)


def test_the_gust_has_its_peak_and_duration():
    t = np.arange(0.0, 12.0, 1e-4)
    w, _ = wind_at(t, gust=GUST)
    speed = np.hypot(w[:, 0], w[:, 1])
    assert speed.max() == pytest.approx(4.0, abs=1e-12)  # the amplitude, held for hold_s
    held = t[speed >= 4.0 - 1e-12]
    assert held.min() == pytest.approx(3.5, abs=1e-4) and held.max() == pytest.approx(6.5, abs=2e-3)
    active = t[speed > 1e-12]
    assert active.min() == pytest.approx(2.0, abs=2e-4) and active.max() == pytest.approx(9.0, abs=2e-4)
    np.testing.assert_allclose(w[speed > 0, 0], -speed[speed > 0])  # a headwind: along -x
    assert np.all(w[:, 1] == pytest.approx(0.0, abs=1e-12))


def test_the_profile_is_half_way_at_half_the_rise_and_its_rate_is_the_derivative():
    s, _ = gust_profile(np.array([2.75, 7.75]), GUST)
    np.testing.assert_allclose(s, [0.5, 0.5], atol=1e-12)
    t = np.linspace(0.0, 12.0, 240_001)
    s, rate = gust_profile(t, GUST)
    central = np.gradient(s, t)
    assert np.max(np.abs(rate - central)) < 1e-3 * np.max(np.abs(rate))  # C1: no jump for the difference
    assert np.max(np.abs(rate)) == pytest.approx(0.5 * math.pi / 1.5, rel=1e-6)  # the rise's steepest


def test_a_steady_wind_plus_an_updraft():
    w, rate = wind_at([0.0, 5.0], steady_mps=(-3.0, 0.5), gust=Gust(1.0, 1.0, 10.0, 1.0, 2.0, math.pi / 2))
    np.testing.assert_allclose(w, [[-3.0, 0.5], [-3.0, 2.5]], atol=1e-12)
    np.testing.assert_allclose(rate, [[0.0, 0.0], [0.0, 0.0]], atol=1e-12)
    with pytest.raises(ValueError, match="rise_s"):
        Gust(1.0, 0.0, 1.0, 1.0, 2.0)
