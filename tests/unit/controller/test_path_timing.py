"""Synchronised path timing: the profile against its closed form, the clearance against brute-force sampling."""

import math

import numpy as np
import pytest

from controller.assignment import assign
from controller.errors import ConfigError
from controller.path_timing import PathTimingParams, profile_peaks, progress, synchronised_clearance


def test_profile_closed_form_and_its_derivative():
    rec = PathTimingParams(mode="synchronised", duration_s=8.0).record()
    assert progress(0.0, rec) == (0.0, 0.0)
    assert progress(8.0, rec) == (1.0, 0.0)
    assert progress(20.0, rec) == (1.0, 0.0)
    s, s_dot = progress(4.0, rec)
    assert s == pytest.approx(0.5, abs=1e-15)
    assert s_dot == pytest.approx(math.pi / 16.0, rel=1e-15)  # peak pi / (2 T)
    # s_dot is the derivative of s: central differences, truncation error ~h^2 s''' / 6 < 1e-9
    h = 1e-4
    for t in np.linspace(0.1, 7.9, 17):
        numeric = (progress(t + h, rec)[0] - progress(t - h, rec)[0]) / (2 * h)
        assert progress(t, rec)[1] == pytest.approx(numeric, abs=1e-8)
    assert profile_peaks(8.0) == pytest.approx((math.pi / 16.0, math.pi**2 / 128.0))


def test_free_and_unresolved_timing_fly_free():
    for params in (PathTimingParams(), PathTimingParams(mode="free"), PathTimingParams(mode="synchronised")):
        assert progress(1.0, params.record()) == (1.0, 0.0)


def test_bad_timing_is_refused():
    with pytest.raises(ConfigError, match="mode"):
        PathTimingParams(mode="sync")
    with pytest.raises(ConfigError, match="duration_s"):
        PathTimingParams(duration_s=0.0)


def test_clearance_is_the_sampled_minimum():
    rng = np.random.default_rng(5)
    starts = rng.uniform(-40.0, -20.0, (7, 2))
    targets = rng.uniform(-5.0, 5.0, (7, 2))
    got = synchronised_clearance(starts, targets)
    s = np.linspace(0.0, 1.0, 20001)[:, None, None]
    x = (1 - s) * starts[None] + s * targets[None]  # (S, n, 2)
    d = np.linalg.norm(x[:, :, None, :] - x[:, None, :, :], axis=-1).min(axis=0)
    np.fill_diagonal(d, np.inf)
    # sampling at ds = 5e-5 overestimates a quadratic minimum by at most |dd| ds^2 / 8 ~ 1e-8 m here
    np.testing.assert_allclose(got, d, rtol=0, atol=1e-6)


def test_capt_targets_keep_the_turpin_bound():
    # (p_i - p_j).(g_i - g_j) >= 0 for the squared-length optimum gives >= min(|dp|, |dg|) / sqrt(2) at every s
    rng = np.random.default_rng(9)
    for _ in range(50):
        starts = rng.uniform(-30.0, 0.0, (6, 2))
        slots = rng.uniform(-30.0, 0.0, (6, 2))
        g = slots[assign(starts, slots, method="capt")]
        dp = np.linalg.norm(starts[:, None] - starts[None], axis=-1)
        dg = np.linalg.norm(g[:, None] - g[None], axis=-1)
        bound = np.minimum(dp, dg) / math.sqrt(2.0)
        np.fill_diagonal(bound, 0.0)
        assert np.all(synchronised_clearance(starts, g) >= bound - 1e-12)
