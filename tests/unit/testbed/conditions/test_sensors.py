"""The sensor model (`testbed.conditions.sensors`) against its closed forms: noise, bias, delay, rate, quantum,
seeds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from controller.errors import ConfigError
from testbed.conditions.seeds import stream
from testbed.conditions.sensors import (
    ALPHA,
    CHANNELS,
    GAMMA,
    N_CHANNELS,
    ChannelNoise,
    Q,
    SensorGroup,
    SensorModel,
    SensorNoise,
    SensorParams,
    SensorTiming,
    V,
    X,
    Z,
    measure,
    preset,
)
from testbed.scenario.schema import build

DT = 0.01  # control period [s] (100 Hz)
WIDTH = 8  # columns of the plant state (the six measured ones, thrust, elevator)


def noise(**channels: ChannelNoise) -> SensorNoise:
    return SensorNoise(**channels)


def fly(model: SensorModel, truth: np.ndarray) -> np.ndarray:
    """The measurements (T, n, 8) of a truth (T, n, 8), one step per tick from tick 0."""
    out = np.empty_like(truth)
    for k in range(truth.shape[0]):
        model.step(k, truth[k], out[k])
    return out


def ramp_truth(ticks: int, n: int) -> np.ndarray:
    """A truth that changes every tick: follower i, channel c at tick k is (i + 1) (c + 1) + 0.01 k."""
    k = np.arange(ticks)[:, None, None]
    i = np.arange(n)[None, :, None]
    c = np.arange(WIDTH)[None, None, :]
    return (i + 1.0) * (c + 1.0) + 0.01 * k + 0.0 * c


def reference_draws(seed: int, follower: int, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """The stream's draws as the model documents them: 6 bias normals, then 6 normals per tick."""
    g = stream(seed, "sensors", follower)
    return g.standard_normal(N_CHANNELS), g.standard_normal((ticks, N_CHANNELS))


# --------------------------------------------------------------------------------------------------------
# perfect channels
# --------------------------------------------------------------------------------------------------------


def test_perfect_channels_are_bit_identical_copies_of_the_truth():
    n, ticks = 3, 40
    rng = np.random.default_rng(5)
    truth = rng.normal(size=(ticks, n, WIDTH)) * 10.0 ** rng.integers(-300, 300, size=(ticks, n, WIDTH))
    truth[3, 0, :] = [-0.0, 0.0, np.nan, np.inf, -np.inf, 5e-324, -1e-310, -0.0]
    model = SensorModel(SensorParams(), n, seed=1, chunk_ticks=7, control_dt_s=DT)
    assert SensorParams().perfect
    out = fly(model, truth)
    assert np.array_equal(out.view(np.uint64), truth.view(np.uint64))


# --------------------------------------------------------------------------------------------------------
# noise and bias
# --------------------------------------------------------------------------------------------------------

SIGMAS = (0.5, 2.0, 0.1, 0.01, 0.003, 0.02)


def test_noise_sigma_is_as_specified():
    """Per channel, N = 20 followers x 10,000 ticks = 200,000 independent samples of the error (sampled every
    tick, no bias).  (N - 1) s^2 / sigma^2 is chi-square with N - 1 degrees of freedom, so s / sigma lies in
    [sqrt(chi2(0.0005) / (N - 1)), sqrt(chi2(0.9995) / (N - 1))] = [0.9948, 1.0052] with probability 99.9 %
    (the seed is fixed: the test is deterministic; the interval says what a correct model gives)."""
    n, ticks = 20, 10_000
    params = SensorParams(noise=noise(**{c: ChannelNoise(sigma=s) for c, s in zip(CHANNELS, SIGMAS)}))
    truth = ramp_truth(ticks, n)
    error = fly(SensorModel(params, n, seed=3, chunk_ticks=999, control_dt_s=DT), truth) - truth
    samples = n * ticks
    lo, hi = (math.sqrt(stats.chi2.ppf(p, samples - 1) / (samples - 1)) for p in (0.0005, 0.9995))
    for c, sigma in enumerate(SIGMAS):
        ratio = error[:, :, c].std(ddof=1) / sigma
        assert lo <= ratio <= hi, (CHANNELS[c], ratio, lo, hi)
    assert np.array_equal(error[:, :, N_CHANNELS:], np.zeros((ticks, n, WIDTH - N_CHANNELS)))


def test_the_drawn_bias_is_the_streams_first_draw_and_has_bias_sigma():
    """bias_i = bias + bias_sigma zeta_i, zeta_i the first 6 normals of follower i's stream (exactly); over
    5,000 followers the drawn part has standard deviation bias_sigma (chi-square 99.9 % interval, as above)
    and mean 0 (within 3.29 standard errors, the two-sided 99.9 % normal bound)."""
    fixed = (1.0, -2.0, 0.3, 0.01, -0.02, 0.005)
    spread = (0.5, 3.5, 0.5, 0.0, 0.0087, 0.002)
    params = SensorParams(
        noise=noise(**{c: ChannelNoise(bias=b, bias_sigma=s) for c, b, s in zip(CHANNELS, fixed, spread)})
    )
    n = 5000
    model = SensorModel(params, n, seed=11, chunk_ticks=1, control_dt_s=DT)
    for i in (0, 1, n - 1):
        zeta, _ = reference_draws(11, i, 0)
        np.testing.assert_array_equal(model.bias[i], np.asarray(fixed) + np.asarray(spread) * zeta)
    lo, hi = (math.sqrt(stats.chi2.ppf(p, n - 1) / (n - 1)) for p in (0.0005, 0.9995))
    for c, (b, s) in enumerate(zip(fixed, spread)):
        drawn = model.bias[:, c] - b
        if s == 0.0:
            assert np.all(drawn == 0.0)
            continue
        assert lo <= drawn.std(ddof=1) / s <= hi, CHANNELS[c]
        assert abs(drawn.mean()) <= 3.29 * s / math.sqrt(n), CHANNELS[c]


def test_the_mean_error_is_the_bias():
    """Over 20,000 ticks each follower's mean error per channel is its bias (fixed + drawn) within 4 standard
    errors sigma / sqrt(T) (two-sided probability 6e-5 each, 3e-3 for all 48 follower-channels together)."""
    n, ticks = 8, 20_000
    params = SensorParams(
        noise=noise(
            **{
                c: ChannelNoise(sigma=s, bias=0.1 * (c_index + 1), bias_sigma=s)
                for c_index, (c, s) in enumerate(zip(CHANNELS, SIGMAS))
            }
        )
    )
    truth = ramp_truth(ticks, n)
    model = SensorModel(params, n, seed=4, chunk_ticks=4096, control_dt_s=DT)
    mean_error = (fly(model, truth) - truth)[:, :, :N_CHANNELS].mean(axis=0)
    bound = 4.0 * np.asarray(SIGMAS) / math.sqrt(ticks)
    assert np.all(np.abs(mean_error - model.bias) <= bound), (mean_error - model.bias) / bound


# --------------------------------------------------------------------------------------------------------
# delay and rate
# --------------------------------------------------------------------------------------------------------

# (rate_hz, delay_s) per group at 100 Hz, and what they are in ticks (m, d)
TIMING = SensorTiming(
    position=SensorGroup(rate_hz=10.0, delay_s=0.05),
    airspeed=SensorGroup(rate_hz=None, delay_s=0.03),
    flight_path=SensorGroup(rate_hz=25.0, delay_s=0.0),
    alpha=SensorGroup(rate_hz=100.0, delay_s=0.0),
    pitch_rate=SensorGroup(rate_hz=20.0, delay_s=0.07),
)
TICKS = {X: (10, 5), Z: (10, 5), V: (1, 3), GAMMA: (4, 0), ALPHA: (1, 0), Q: (5, 7)}


def test_the_record_has_the_ticks():
    record = SensorParams(timing=TIMING).record(DT)
    assert [(int(record.every[c]), int(record.delay[c])) for c in range(N_CHANNELS)] == [TICKS[c] for c in range(6)]


def test_a_step_in_the_truth_appears_at_the_next_sample_plus_the_delay():
    """Truth 0 before tick 37, 1 from it; noiseless.  Channel c (every m, delay d) shows 1 from tick
    ceil(37 / m) m + d on, exactly, and 0 before."""
    n, ticks, step = 2, 80, 37
    truth = np.zeros((ticks, n, WIDTH))
    truth[step:] = 1.0
    out = fly(SensorModel(SensorParams(timing=TIMING), n, seed=0, chunk_ticks=16, control_dt_s=DT), truth)
    for c, (m, d) in TICKS.items():
        first = -(-step // m) * m + d
        seen = out[:, :, c]
        assert np.all(seen[:first] == 0.0) and np.all(seen[first:] == 1.0), (CHANNELS[c], first)
    assert first == 47  # pitch rate: the sample at tick 40, 7 ticks late


def test_samples_change_only_on_sample_ticks_and_equal_the_closed_form():
    """With noise, channel c changes exactly at the ticks k > d with (k - d) = 0 mod m (a new sample becomes
    visible) and holds between; at every tick it equals the closed form s(j*), j* = m floor(max(k - d, 0) / m),
    s(j) = truth(j) + b + sigma w(j) from follower i's stream, bit for bit."""
    n, ticks, seed = 3, 300, 9
    params = SensorParams(
        timing=TIMING, noise=noise(**{c: ChannelNoise(sigma=s, bias_sigma=s) for c, s in zip(CHANNELS, SIGMAS)})
    )
    truth = ramp_truth(ticks, n)
    out = fly(SensorModel(params, n, seed=seed, chunk_ticks=64, control_dt_s=DT), truth)
    k = np.arange(1, ticks)
    for c, (m, d) in TICKS.items():
        changed = np.any(out[1:, :, c] != out[:-1, :, c], axis=1)
        np.testing.assert_array_equal(changed, (k > d) & ((k - d) % m == 0), err_msg=CHANNELS[c])
    sigma = np.asarray(SIGMAS)
    for i in range(n):
        zeta, w = reference_draws(seed, i, ticks)
        b = sigma * zeta
        for c, (m, d) in TICKS.items():
            j = m * (np.maximum(np.arange(ticks) - d, 0) // m)
            expected = (truth[j, i, c] + b[c]) + sigma[c] * w[j, c]
            np.testing.assert_array_equal(out[:, i, c], expected, err_msg=CHANNELS[c])


# --------------------------------------------------------------------------------------------------------
# quantisation
# --------------------------------------------------------------------------------------------------------


def test_quantised_outputs_are_multiples_of_the_quantum_within_half_of_it():
    """Noiseless: |measurement - truth| <= quantum / 2 (times 1 + 1e-12 for the rounding of v / q and q k),
    and measurement / quantum a whole number (within 1e-9); with noise, still whole multiples."""
    quanta = (0.25, 0.5, 0.1, 0.001, 2.0 * math.pi / 4096.0, 1e-4)
    n, ticks = 4, 500
    truth = np.random.default_rng(2).uniform(-50.0, 50.0, size=(ticks, n, WIDTH))
    for sigma in (0.0, 0.3):
        params = SensorParams(
            noise=noise(**{c: ChannelNoise(sigma=sigma, quantum=q) for c, q in zip(CHANNELS, quanta)})
        )
        out = fly(SensorModel(params, n, seed=0, chunk_ticks=100, control_dt_s=DT), truth)
        for c, q in enumerate(quanta):
            counts = out[:, :, c] / q
            assert np.max(np.abs(counts - np.rint(counts))) <= 1e-9, CHANNELS[c]
            if sigma == 0.0:
                assert np.max(np.abs(out[:, :, c] - truth[:, :, c])) <= 0.5 * q * (1.0 + 1e-12), CHANNELS[c]


# --------------------------------------------------------------------------------------------------------
# determinism
# --------------------------------------------------------------------------------------------------------


def test_the_same_seed_gives_the_same_measurements_whatever_the_chunk_and_the_formation():
    """Follower i's measurements for n = 3 and n = 5, chunks of 1, 7 and 1000 ticks agree bit for bit; the
    x channel is the same when the other channels are noiseless; another seed differs."""
    params = preset("gps")
    ticks = 120
    runs = {
        (n, chunk): fly(SensorModel(params, n, seed=21, chunk_ticks=chunk, control_dt_s=DT), ramp_truth(ticks, n))
        for n, chunk in ((3, 1000), (3, 1), (5, 7))
    }
    reference = runs[(3, 1000)]
    for out in runs.values():
        assert np.array_equal(out[:, :3], reference)
    only_x = SensorParams(timing=params.timing, noise=SensorNoise(x=params.noise.x))
    out_x = fly(SensorModel(only_x, 3, seed=21, chunk_ticks=13, control_dt_s=DT), ramp_truth(ticks, 3))
    assert np.array_equal(out_x[:, :, X], reference[:, :, X])
    other = fly(SensorModel(params, 3, seed=22, chunk_ticks=1000, control_dt_s=DT), ramp_truth(ticks, 3))
    assert np.all(other[:, :, [X, Z, V, GAMMA, Q]] != reference[:, :, [X, Z, V, GAMMA, Q]])


# --------------------------------------------------------------------------------------------------------
# the refill protocol
# --------------------------------------------------------------------------------------------------------


def test_the_kernel_refuses_ticks_outside_the_draws_and_out_of_order():
    model = SensorModel(preset("rtk"), 2, seed=0, chunk_ticks=3, control_dt_s=DT)
    truth, out = np.zeros((2, WIDTH)), np.zeros((2, WIDTH))
    args = (model.draws, model.bias, model.record, model.buffers, out)
    with pytest.raises(ValueError, match="in order"):
        measure(1, truth, *args)
    for k in range(3):
        measure(k, truth, *args)
    assert model.draws_until == 3
    with pytest.raises(ValueError, match="refill first"):
        measure(3, truth, *args)
    with pytest.raises(ValueError, match="only at draws_until = 3"):
        model.refill(4)
    model.refill(3)
    measure(3, truth, *args)
    assert model.draws_until == 6


# --------------------------------------------------------------------------------------------------------
# parameters, refusals and presets
# --------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: ChannelNoise(sigma=-1.0), "sigma = -1.0: must be a finite number >= 0"),
        (lambda: ChannelNoise(bias=math.nan), "bias = nan: must be a finite number"),
        (lambda: ChannelNoise(quantum=True), "quantum = True: must be a finite number >= 0"),
        (lambda: SensorGroup(rate_hz=0.0), "rate_hz = 0.0: must be > 0 Hz"),
        (lambda: SensorGroup(delay_s=11.0), "delay_s = 11.0: must be in 0 .. 10 s"),
    ],
)
def test_bad_values_are_refused_naming_the_field(make, message):
    with pytest.raises(ConfigError, match=f"^{message}"):
        make()


@pytest.mark.parametrize(
    ("group", "message"),
    [
        (SensorGroup(rate_hz=30.0), "sensors.timing.position.rate_hz = 30.0: must divide the control rate 100 Hz"),
        (SensorGroup(rate_hz=200.0), "sensors.timing.position.rate_hz = 200.0: must divide the control rate"),
        (SensorGroup(delay_s=0.015), "sensors.timing.position.delay_s = 0.015: must be a whole number of control"),
    ],
)
def test_rates_and_delays_off_the_control_grid_are_refused(group, message):
    with pytest.raises(ConfigError, match=f"^{message}"):
        SensorModel(SensorParams(timing=SensorTiming(position=group)), 1, seed=0, control_dt_s=DT)


def test_rates_and_delays_on_the_grid_pass_despite_rounding():
    # 100 / 3 Hz and 0.12 s (0.12 / 0.01 = 11.999999999999998) are whole numbers of ticks
    group = SensorGroup(rate_hz=100.0 / 3.0, delay_s=0.12)
    record = SensorParams(timing=SensorTiming(position=group)).record(DT)
    assert (int(record.every[X]), int(record.delay[X])) == (3, 12)


def test_a_mapping_builds_and_a_refusal_names_its_path():
    params = build(
        SensorParams,
        {"timing": {"position": {"rate_hz": 10, "delay_s": 0.1}}, "noise": {"z": {"sigma": 3}}},
        "",
        "s.yaml",
    )
    assert params.timing.position == SensorGroup(10.0, 0.1) and params.noise.z.sigma == 3.0
    with pytest.raises(ConfigError, match=r"^s\.yaml: noise\.q\.bias_sigma = -1: must be a finite number >= 0"):
        build(SensorParams, {"noise": {"q": {"bias_sigma": -1}}}, "", "s.yaml")


def test_the_presets_have_their_datasheet_class_values():
    rtk, gps = preset("rtk"), preset("gps")
    assert preset("perfect") == SensorParams()
    # RTK: 0.02 m CEP / R50 at a 10 km baseline -> sigma 0.017 m per horizontal axis, 0.030 m vertical
    assert rtk.noise.x.sigma == 0.017 and rtk.noise.z.sigma == 0.030
    # GPS: total per-axis 1-sigma (bias and white noise) 1.5-2.5 m horizontal, 3-5 m vertical
    assert 1.5 <= math.hypot(gps.noise.x.sigma, gps.noise.x.bias_sigma) <= 2.5
    assert 3.0 <= math.hypot(gps.noise.z.sigma, gps.noise.z.bias_sigma) <= 5.0
    # the navigation solution every tick, the raw fixes at the receiver's rate and latency, with the same errors
    for params, every, delay in ((rtk, 1, 0), (gps, 1, 0), (preset("rtk_raw"), 10, 10), (preset("gps_raw"), 20, 20)):
        record = params.record(DT)
        assert (int(record.every[X]), int(record.delay[X])) == (every, delay)
        assert not params.perfect and params.noise == (rtk if params.noise.x == rtk.noise.x else gps).noise
    with pytest.raises(ConfigError, match=r"airspeed\.rate_hz = 20\.0: must divide the control rate 30 Hz"):
        preset("gps_raw").record(1.0 / 30.0)
    with pytest.raises(ConfigError, match="sensors preset = 'rtx': must be one of perfect, rtk, gps"):
        preset("rtx")
