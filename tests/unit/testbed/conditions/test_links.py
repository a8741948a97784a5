"""Tests of testbed.conditions.links (delay, Bernoulli and Gilbert-Elliott loss, link failure), against closed forms.

Every random test runs a fixed seed, so it is deterministic; each tolerance is the 99.9 % interval of the
statistic under the model (stated at the test), i.e. the test would fail about once in a thousand seeds
if the implementation were right, and fails surely if the rate or the burst law is wrong by more than the
interval's half-width."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from controller.errors import ConfigError
from controller.observer import (
    N_AXES,
    N_LEVELS,
    POSITION,
    VELOCITY,
    CommunicationGraph,
    Inbox,
    ObserverParams,
    empty_inbox,
    hear_broadcasts,
    observer_follower_step_heard,
)
from testbed.conditions.links import (
    CHAIN_DRAW,
    LEADER,
    N_DRAWS,
    BernoulliLoss,
    GilbertElliottLoss,
    LinkModel,
    LinkParams,
    LinkSpec,
    Messages,
    draws_cover,
    transmit,
)
from testbed.conditions.seeds import stream

DT = 0.01
SEED = 13
# leader -> 1 -> 2 -> 3 (1-based, as in the scenario files)
CHAIN3 = CommunicationGraph.from_edges(3, pinned=[1], edges=[(1, 2), (2, 3)])


def complete_graph(n: int) -> CommunicationGraph:
    """Every follower hears the leader and every other follower: n + n (n - 1) channels."""
    return CommunicationGraph.from_edges(
        n, pinned=range(1, n + 1), edges=[(j, i) for i in range(1, n + 1) for j in range(1, n + 1) if i != j]
    )


class Bench:
    """A link model and the controller-side heard arrays, stepped with given estimates."""

    def __init__(self, graph: CommunicationGraph, params: LinkParams, seed: int = SEED, chunk: int = 1000) -> None:
        self.graph = graph
        self.model = LinkModel(graph, params, graph.n, seed, DT, chunk)
        edges = graph.record().indices.shape[0]
        self.inbox = empty_inbox(graph.n, edges)
        self.heard, self.heard_sent = self.inbox.messages, self.inbox.sent
        self.heard_leader, self.heard_leader_sent = self.inbox.leader, self.inbox.leader_sent
        self.k = 0

    def tick(self, estimate: np.ndarray, leader: np.ndarray) -> None:
        m = self.model
        if not draws_cover(self.k, m.state, m.draws):
            m.refill(self.k)
        messages = Messages(estimate, self.inbox)
        transmit(self.k, self.k * DT, leader, m.arrays, messages)
        self.k += 1

    def run(self, ticks: int) -> None:
        """``ticks`` ticks of constant messages (the loss statistics do not depend on the values)."""
        estimate, leader = np.zeros((N_LEVELS, N_AXES, self.graph.n)), np.zeros((N_LEVELS, N_AXES))
        for _ in range(ticks):
            self.tick(estimate, leader)


def signed_estimates(n: int, k: int) -> np.ndarray:
    """Estimates that name their sender and tick: follower j's position x at tick k is 1000 (j + 1) + k."""
    est = np.zeros((N_LEVELS, N_AXES, n))
    est[POSITION, 0] = 1000.0 * (np.arange(n) + 1) + k
    est[VELOCITY, 0] = 30.0
    return est


def signed_leader(k: int) -> np.ndarray:
    return np.array([[-1000.0 - k, 0.0], [30.0, 0.0]])


# -- loss ---------------------------------------------------------------------------------------------


def test_bernoulli_loss_rate_inside_its_binomial_interval() -> None:
    # 36 independent channels x 10,000 ticks = 360,000 messages, each lost with p = 0.1: the count of losses
    # is Binomial(N, p); its exact 99.9 % interval is N p +- 3.29 sqrt(N p (1 - p)) = 36,000 +- 592 messages.
    p = 0.1
    bench = Bench(complete_graph(6), LinkParams(LinkSpec(loss=BernoulliLoss(p))))
    bench.run(10_000)
    total = bench.model.statistics()["total"]
    lo, hi = stats.binom.interval(0.999, total["sent"], p)
    assert total["sent"] == 36 * 10_000 and total["blocked"] == 0
    assert lo <= total["lost"] <= hi, (total["lost"], lo, hi)
    assert total["delivered"] == total["sent"] - total["lost"]  # no delay: nothing in flight
    # the run lengths of independent losses are geometric, mean 1 / (1 - p)
    assert total["mean_burst_length"] == pytest.approx(1.0 / (1.0 - p), rel=0.02)


def markov_loss_variance(chain: GilbertElliottLoss) -> float:
    """Asymptotic variance per message of the loss indicator's mean under the stationary chain:
    r (1 - r) + 2 (l_B - l_G)^2 pi_B pi_G lambda / (1 - lambda), lambda = 1 - p_gb - p_bg (the lag-k
    covariance of the indicators is (l_B - l_G)^2 pi_B pi_G lambda^k)."""
    r, pi_b = chain.loss_rate, chain.stationary_bad
    lam = 1.0 - chain.p_good_to_bad - chain.p_bad_to_good
    return r * (1.0 - r) + 2.0 * (chain.loss_bad - chain.loss_good) ** 2 * pi_b * (1.0 - pi_b) * lam / (1.0 - lam)


def batches(bench: Bench, count: int, ticks: int) -> np.ndarray:
    """The loss rate of each of ``count`` consecutive batches of ``ticks`` ticks, over all channels."""
    rates = []
    for _ in range(count):
        lost0, sent0 = bench.model.state.lost.sum(), bench.model.state.sent.sum()
        bench.run(ticks)
        rates.append((bench.model.state.lost.sum() - lost0) / (bench.model.state.sent.sum() - sent0))
    return np.array(rates)


def test_gilbert_elliott_stationary_loss_rate_inside_its_interval() -> None:
    # pi_B = 0.05 / 0.25 = 0.2, rate = 0.2 * 0.8 + 0.8 * 0.02 = 0.176.  Correlated losses: the chain forgets
    # in 1 / (p_gb + p_bg) = 4 ticks, so the mean over N messages has the variance markov_loss_variance / N
    # (7x the binomial one here).  36 channels x 40 batches of 500 ticks (720,000 messages): the rate within
    # z_0.9995 = 3.29 of those standard errors.  The batches (500 ticks >> 4) are independent means, so their
    # sample variance checks that variance: s^2 / sigma^2 inside the chi-square(39) 99.9 % interval.
    chain = GilbertElliottLoss(p_good_to_bad=0.05, p_bad_to_good=0.2, loss_good=0.02, loss_bad=0.8)
    assert chain.loss_rate == pytest.approx(0.176, rel=1e-12)
    bench = Bench(complete_graph(6), LinkParams(LinkSpec(loss=chain)))
    count, ticks = 40, 500
    rates = batches(bench, count, ticks)
    total = bench.model.statistics()["total"]
    sigma2 = markov_loss_variance(chain)
    z = stats.norm.ppf(0.9995)
    assert abs(total["loss_rate"] - chain.loss_rate) < z * math.sqrt(sigma2 / total["sent"])
    ratio = rates.var(ddof=1) / (sigma2 / (bench.model.n_channels * ticks))
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], count - 1) / (count - 1)
    assert lo < ratio < hi, (ratio, lo, hi)


def test_gilbert_elliott_mean_burst_length_is_one_over_p_bad_to_good() -> None:
    # l_B = 1, l_G = 0: a burst is a sojourn in B, geometric with mean 1 / p_bg = 5 and variance
    # (1 - p_bg) / p_bg^2 = 20; the mean of M independent bursts within 3.29 sqrt(20 / M) of 5 (99.9 %;
    # M ~ 14,000 here, so +-0.12).  The loss rate is pi_B = 0.2, within the interval of the test above.
    p_gb, p_bg = 0.05, 0.2
    bench = Bench(complete_graph(6), LinkParams(LinkSpec(loss=GilbertElliottLoss(p_gb, p_bg, 0.0, 1.0))))
    bench.run(10_000)
    total = bench.model.statistics()["total"]
    bursts = total["lost"] / total["mean_burst_length"]
    half_width = stats.norm.ppf(0.9995) * math.sqrt((1.0 - p_bg) / p_bg**2 / bursts)
    assert abs(total["mean_burst_length"] - 1.0 / p_bg) < half_width, (total["mean_burst_length"], half_width)
    chain = GilbertElliottLoss(p_gb, p_bg, 0.0, 1.0)
    assert abs(total["loss_rate"] - 0.2) < 3.29 * math.sqrt(markov_loss_variance(chain) / total["sent"])


def test_bernoulli_is_the_chain_that_stays_good() -> None:
    chain = BernoulliLoss(0.3).chain()
    assert (chain.p_good_to_bad, chain.stationary_bad, chain.loss_good, chain.loss_rate) == (0.0, 0.0, 0.3, 0.3)
    assert GilbertElliottLoss(0.0, 0.0).stationary_bad == 0.0  # a chain that never moves starts in G


# -- delay and failure --------------------------------------------------------------------------------


def test_a_message_arrives_exactly_delay_ticks_after_it_is_sent() -> None:
    # leader -> 1 without delay, 1 -> 2 three ticks, 2 -> 3 five ticks.  Before the first arrival the
    # receiver's own estimate stands in, stamped now (age 0).
    delays = {(LEADER, 1): 0, (1, 2): 3, (2, 3): 5}
    params = LinkParams(edges={key: LinkSpec(delay_s=d * DT) for key, d in delays.items()})
    bench = Bench(CHAIN3, params)
    edge_12, edge_23 = 0, 1  # CSR order: follower 2's in-edge, then follower 3's
    for k in range(40):
        est = signed_estimates(3, k)
        bench.tick(est, signed_leader(k))
        assert bench.heard_leader[POSITION, 0, 0] == -1000.0 - k and bench.heard_leader_sent[0] == k * DT
        for edge, sender, receiver, d in ((edge_12, 0, 1, 3), (edge_23, 1, 2, 5)):
            if k >= d:
                assert bench.heard[POSITION, 0, edge] == 1000.0 * (sender + 1) + (k - d), (k, edge)
                assert bench.heard_sent[edge] == pytest.approx((k - d) * DT, abs=1e-12)
            else:
                assert bench.heard[POSITION, 0, edge] == est[POSITION, 0, receiver]
                assert bench.heard_sent[edge] == k * DT
        log = bench.model.state.log
        np.testing.assert_array_equal(log["link_delivered"], [1, k >= 3, k >= 5])
        np.testing.assert_array_equal(log["link_waiting"], [0, k < 3, k < 5])
        if k >= 5:
            np.testing.assert_allclose(log["link_age_max_s"], [0.0, 3 * DT, 5 * DT], atol=1e-12)
            np.testing.assert_array_equal(log["link_leader_age_s"][1:], np.nan)
    stats_by_edge = {(c["sender"], c["receiver"]): c for c in bench.model.statistics()["channels"]}
    assert stats_by_edge[(1, 2)]["in_flight"] == 3 and stats_by_edge[(2, 3)]["in_flight"] == 5
    assert stats_by_edge[(2, 3)]["delivered"] == 40 - 5


def test_nothing_arrives_from_the_failure_time_on() -> None:
    # 1 -> 2 fails at 0.5 s (tick 50) with a 2-tick delay: the last message to arrive was sent at tick 47
    # and arrives at tick 49; from tick 50 on follower 2 keeps it and its age grows by dt a tick.
    params = LinkParams(edges={(1, 2): LinkSpec(delay_s=2 * DT, fail_time_s=0.5)})
    bench = Bench(CHAIN3, params)
    for k in range(120):
        bench.tick(signed_estimates(3, k), signed_leader(k))
        if k >= 49:
            assert bench.heard[POSITION, 0, 0] == 1000.0 + 47
            assert bench.heard_sent[0] == pytest.approx(0.47, abs=1e-12)
            assert bench.model.state.log["link_age_max_s"][1] == pytest.approx(k * DT - 0.47, abs=1e-12)
        if k >= 50:
            assert bench.model.state.log["link_delivered"][1] == 0
    edge = bench.model.statistics()["channels"][1]
    assert (edge["sender"], edge["receiver"]) == (1, 2)
    assert edge["delivered"] == 48 and edge["blocked"] == 120 - 48 and edge["in_flight"] == 0
    assert bench.heard[POSITION, 0, 1] == 2000.0 + 119  # 2 -> 3 untouched


def test_zero_delay_and_no_loss_hear_exactly_the_broadcasts() -> None:
    # The link model with perfect links fills the heard arrays as controller_tick does itself.
    graph = complete_graph(4)
    bench = Bench(graph, LinkParams())
    rng = np.random.default_rng(3)
    rec = graph.record()
    expect = [np.zeros_like(a) for a in (bench.heard, bench.heard_sent, bench.heard_leader, bench.heard_leader_sent)]
    for k in range(20):
        est, leader = rng.normal(size=(N_LEVELS, N_AXES, 4)), rng.normal(size=(N_LEVELS, N_AXES))
        bench.tick(est, leader)
        hear_broadcasts(k * DT, est, leader, rec, Inbox(*expect))
        for got, want in zip((bench.heard, bench.heard_sent, bench.heard_leader, bench.heard_leader_sent), expect):
            np.testing.assert_array_equal(got, want)


def test_observer_behind_delayed_links_converges_as_without_delay() -> None:
    # A constant-velocity leader (30, -2) m/s, every link 50 ms (5 ticks) late, no loss, zero initial estimates
    # on CHAIN3: the messages carried by their own velocity are exact once their senders have converged, so
    # after 30 s every estimate is the leader's to round-off (1e-9 m, 1e-12 m/s at |p| ~ 1e3 m), as without delay.
    rec, gains = CHAIN3.record(), ObserverParams().record()
    v = np.array([30.0, -2.0])
    bench = Bench(CHAIN3, LinkParams(LinkSpec(delay_s=5 * DT)))
    estimate, out = np.zeros((N_LEVELS, N_AXES, 3)), np.zeros((N_LEVELS, N_AXES, 3))
    ticks = 3000
    for k in range(ticks):
        bench.tick(estimate, np.array([[10.0, 0.0] + v * k * DT, v]))
        for i in range(3):
            observer_follower_step_heard(i, estimate, bench.inbox, k * DT, DT, rec, gains, out)
        estimate, out = out, estimate
    truth = np.array([10.0, 0.0]) + v * ticks * DT
    assert np.abs(estimate[POSITION] - truth[:, None]).max() < 1e-9
    assert np.abs(estimate[VELOCITY] - v[:, None]).max() < 1e-12


# -- the seed rule ------------------------------------------------------------------------------------


def lossy_run(seed: int, chunk: int, params: LinkParams | None = None, ticks: int = 300) -> tuple[np.ndarray, ...]:
    """Heard values at every tick and the final counters of a lossy, delayed run."""
    params = params or LinkParams(LinkSpec(delay_s=2 * DT, loss=GilbertElliottLoss(0.1, 0.3, 0.05, 0.9)))
    bench = Bench(CHAIN3, params, seed=seed, chunk=chunk)
    trace = []
    for k in range(ticks):
        bench.tick(signed_estimates(3, k), signed_leader(k))
        trace.append(np.concatenate([bench.heard.ravel(), bench.heard_leader.ravel(), bench.heard_sent]))
    s = bench.model.state
    return np.array(trace), s.lost.copy(), s.delivered.copy(), s.bursts.copy()


def test_same_seed_same_draws_whatever_the_chunk_size_and_another_seed_differs() -> None:
    ref = lossy_run(SEED, 1000)
    for chunk in (1, 7, 64, 299):
        for a, b in zip(lossy_run(SEED, chunk), ref):
            np.testing.assert_array_equal(a, b)
    other = lossy_run(SEED + 1, 1000)
    assert not np.array_equal(other[0], ref[0]) and not np.array_equal(other[1], ref[1])


def test_a_receivers_draws_are_its_own_stream() -> None:
    # The rule: receiver i's channels (leader first, then in-edges by sender) take N_DRAWS uniforms per tick
    # each from stream(seed, "links", i), in tick order.
    graph = complete_graph(4)
    model = LinkModel(graph, LinkParams(), 4, SEED, DT, chunk_ticks=50)
    first = model.record.channels_of
    for i in range(4):
        own = stream(SEED, "links", i).random((100, first[i + 1] - first[i], N_DRAWS))
        np.testing.assert_array_equal(model.draws[:, first[i] : first[i + 1]], own[:50])
    model.refill(50)
    for i in range(4):
        own = stream(SEED, "links", i).random((100, first[i + 1] - first[i], N_DRAWS))
        np.testing.assert_array_equal(model.draws[:, first[i] : first[i + 1]], own[50:])
    assert model.channel_names[:4] == ((LEADER, 1), (2, 1), (3, 1), (4, 1))
    assert CHAIN_DRAW < N_DRAWS


def test_the_links_of_one_follower_do_not_change_another_followers_draws() -> None:
    # Making 2 -> 3 lossless changes what 3 hears but not what 2 hears (1 -> 2 draws from follower 2's stream).
    base = LinkParams(LinkSpec(loss=BernoulliLoss(0.3)))
    changed = LinkParams(LinkSpec(loss=BernoulliLoss(0.3)), {(2, 3): LinkSpec()})
    a, b = lossy_run(SEED, 100, base), lossy_run(SEED, 100, changed)
    np.testing.assert_array_equal(a[1][:2], b[1][:2])  # lost on leader -> 1, 1 -> 2
    assert a[1][2] > 0 and b[1][2] == 0


# -- refusals -----------------------------------------------------------------------------------------


def test_refusals_are_one_line() -> None:
    with pytest.raises(ConfigError, match=r"1\.5 control ticks .* whole number of ticks"):
        LinkModel(CHAIN3, LinkParams(LinkSpec(delay_s=0.015)), 3, SEED, DT)
    with pytest.raises(ConfigError, match=r"no channel leader -> 2"):
        LinkModel(CHAIN3, LinkParams(edges={(LEADER, 2): LinkSpec()}), 3, SEED, DT)
    with pytest.raises(ConfigError, match=r"no channel 3 -> 1"):
        LinkModel(CHAIN3, LinkParams(edges={(3, 1): LinkSpec()}), 3, SEED, DT)
    with pytest.raises(ConfigError, match="probability"):
        BernoulliLoss(1.5)
    with pytest.raises(ConfigError, match="delay_s"):
        LinkSpec(delay_s=-0.01)
    with pytest.raises(ConfigError, match="followers"):
        LinkModel(CHAIN3, LinkParams(), 4, SEED, DT)
    model = LinkModel(CHAIN3, LinkParams(), 3, SEED, DT, chunk_ticks=10)
    with pytest.raises(ValueError, match="in order"):
        model.refill(20)
    heard = [np.zeros((2, 2, 2)), np.zeros(2), np.zeros((2, 2, 3)), np.zeros(3)]
    with pytest.raises(ValueError, match="in order"):
        transmit(5, 0.05, np.zeros((2, 2)), model.arrays, Messages(np.zeros((2, 2, 3)), Inbox(*heard)))
