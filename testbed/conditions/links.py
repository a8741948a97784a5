"""Late and lossy links between the followers: delay, packet loss and link failure.

Channels.  One channel per edge of the communication graph: each in-edge j -> i of the CSR
(:class:`~controller.observer.GraphRecord`), and leader -> i for each pinned follower i.  Every tick
each sender sends its current message on each of its out-channels (a follower its leader estimate
at the start of the tick, ``estimate[:, :, j]``; the leader its broadcast), and each message is

* lost, by the channel's loss model (below), or
* blocked, if it would arrive at or after the channel's failure time (nothing arrives from then on), or
* delivered ``delay`` ticks after it was sent (a ring buffer of delay + 1 slots per channel; delay 0
  delivers in the tick it was sent, as perfect links do).

The receiver keeps the newest delivered message (by send time) and its send time, in the
controller's ``ControllerBuffers.inbox`` (:class:`controller.observer.Inbox`: the in-edge channels'
messages and the leader channels'); the observer carries each by its own velocity to the time
it uses it (controller/observer.py, "What follower i heard").  Until a channel has delivered
anything, the receiver's own estimate stands in for its message (sent now), so the edge contributes
nothing new.

Loss: a two-state Markov chain per channel (Gilbert-Elliott), states G (good) and B (bad):

    P(G -> B) = p_good_to_bad,   P(B -> G) = p_bad_to_good      (per tick)
    P(lost | G) = loss_good,     P(lost | B) = loss_bad

The chain starts in its stationary law, pi_B = p_gb / (p_gb + p_bg) (pi_B = 0 if both are 0), so the
loss rate of every tick is pi_B l_B + (1 - pi_B) l_G.  The state at tick k decides the loss of the
message sent at tick k; the chain then steps.  With l_B = 1 and l_G = 0 the losses come in bursts,
the bad sojourns, of geometric length with mean 1 / p_bad_to_good.  Bernoulli(p) loss is the chain
that never leaves G with l_G = p.

Random draws (the seed rule).  Receiver i's channels draw from ``testbed.conditions.seeds.stream(seed, "links",
i)`` only: per tick, per channel of i in the order (its leader channel if pinned, then its in-edges in
CSR order, i.e. senders increasing), :data:`N_DRAWS` uniforms on [0, 1): ``LOSS_DRAW`` (lost iff
u < the state's loss probability) and ``CHAIN_DRAW`` (the chain's step; at tick 0 its stationary
start, bad iff u < pi_B).  Every channel draws both whatever its model, in tick order, in chunks of
``chunk_ticks`` ticks (:meth:`LinkModel.refill`).  So the draws depend neither on the chunk size
nor on the other followers or their links, and another seed gives another realisation.

Delay and failure are given in seconds: the delay must be a whole number of control ticks (else a
:class:`~controller.errors.ConfigError`); the failure time is the first tick at or after it.

Code: :class:`LinkParams` (parameters for all edges, overrides per edge); :class:`LinkModel` (owns
the generators, the record, the state and the draws); the compiled :func:`transmit` (one tick).
Per tick, before ``controller_tick`` (built with ``external_links=True``):

    if not draws_cover(k, state, draws): model.refill(k)     # back in Python
    transmit(k, t, leader, model.arrays, B)      # B: the estimates broadcast and the inbox

with ``t`` the time ``controller_tick`` receives (its t_rel).  ``state.log`` then holds this tick's
per-follower numbers, :data:`LINK_LOG_FIELDS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np

from controller.errors import ConfigError
from controller.formation_controller import ControllerBuffers
from controller.jit import jit
from controller.observer import N_AXES, N_LEVELS, CommunicationGraph, GraphRecord, Inbox
from testbed.conditions.seeds import stream

__all__ = [
    "LEADER",
    "LEADER_SENDER",
    "N_DRAWS",
    "LOSS_DRAW",
    "CHAIN_DRAW",
    "MAX_DELAY_S",
    "LINK_LOG_FIELDS",
    "LINK_LOG_DTYPE",
    "BernoulliLoss",
    "GilbertElliottLoss",
    "LinkSpec",
    "LinkParams",
    "LinkRecord",
    "LinkState",
    "LinkArrays",
    "Messages",
    "LinkModel",
    "transmit",
    "draws_cover",
]

LEADER = "leader"
"""The sender of a leader channel in :attr:`LinkParams.edges` keys and in :meth:`LinkModel.statistics`."""
LEADER_SENDER = -1
"""``LinkRecord.sender`` of a leader channel."""
N_DRAWS = 2
"""Uniforms per channel per tick."""
LOSS_DRAW = 0
"""Index of the uniform that decides the loss."""
CHAIN_DRAW = 1
"""Index of the uniform that steps the Gilbert-Elliott chain."""
MAX_DELAY_S = 10.0
"""Longest link delay [s], as the sensors' (:data:`testbed.conditions.sensors.MAX_DELAY_S`): a guard against a
unit slip (ms for s); every channel's ring buffer holds delay / dt + 1 messages, so 1e7 s at 100 Hz would be
119 GiB for the four channels of paper_diamond."""
NEVER = 2**62
"""``LinkRecord.fail_tick`` of a channel that never fails."""

LINK_LOG_FIELDS: tuple[tuple[str, str], ...] = (
    ("link_delivered", "in-channels of the follower (the leader's included) that delivered a message this tick [-]"),
    ("link_waiting", "in-channels that have delivered nothing yet (the follower uses its own estimate there) [-]"),
    ("link_age_max_s", "age t - t_s of the oldest message the follower uses (NaN while every channel waits) [s]"),
    ("link_leader_age_s", "age of the leader message it uses (NaN if not pinned or nothing arrived yet) [s]"),
)
"""The per-follower numbers :func:`transmit` leaves for the log each tick (``LinkState.log``)."""
LINK_LOG_DTYPE = np.dtype([(name, np.float64) for name, _ in LINK_LOG_FIELDS])


# ------------------------------------------------------------------------------------------------
# Parameters
# ------------------------------------------------------------------------------------------------


def _check_probability(name: str, p: float) -> None:
    if not (math.isfinite(p) and 0.0 <= p <= 1.0):
        raise ConfigError(f"links: {name} = {p!r}: must be a probability in [0, 1]")


@dataclass(frozen=True)
class GilbertElliottLoss:
    """Burst loss: the two-state Markov chain of the module docstring (probabilities per tick).

    Attributes:
        p_good_to_bad: P(G -> B) per tick.
        p_bad_to_good: P(B -> G) per tick.
        loss_good: P(lost) in G.
        loss_bad: P(lost) in B.
    """

    p_good_to_bad: float
    p_bad_to_good: float
    loss_good: float = 0.0
    loss_bad: float = 1.0

    def __post_init__(self) -> None:
        for name in ("p_good_to_bad", "p_bad_to_good", "loss_good", "loss_bad"):
            _check_probability(name, getattr(self, name))

    @property
    def stationary_bad(self) -> float:
        """pi_B = p_gb / (p_gb + p_bg), the stationary probability of B (0 if the chain never moves)."""
        rate = self.p_good_to_bad + self.p_bad_to_good
        return self.p_good_to_bad / rate if rate > 0.0 else 0.0

    @property
    def loss_rate(self) -> float:
        """The stationary loss rate pi_B l_B + pi_G l_G."""
        pi_b = self.stationary_bad
        return pi_b * self.loss_bad + (1.0 - pi_b) * self.loss_good

    def chain(self) -> GilbertElliottLoss:
        """Itself (every loss model is a chain, :meth:`BernoulliLoss.chain`)."""
        return self


@dataclass(frozen=True)
class BernoulliLoss:
    """Independent loss: each message lost with ``probability``."""

    probability: float

    def __post_init__(self) -> None:
        _check_probability("probability", self.probability)

    @property
    def loss_rate(self) -> float:
        return self.probability

    def chain(self) -> GilbertElliottLoss:
        """The equivalent chain: never leaves G, loses with p there."""
        return GilbertElliottLoss(0.0, 1.0, self.probability, self.probability)


@dataclass(frozen=True)
class LinkSpec:
    """One channel's link.

    Attributes:
        delay_s: latency [s] in 0 .. :data:`MAX_DELAY_S`, a whole number of control ticks.
        loss: None (lossless), :class:`BernoulliLoss` or :class:`GilbertElliottLoss`.
        fail_time_s: nothing arrives from this time on [s] (None: never fails).
    """

    delay_s: float = 0.0
    loss: BernoulliLoss | GilbertElliottLoss | None = None
    fail_time_s: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.delay_s) and 0.0 <= self.delay_s <= MAX_DELAY_S):
            raise ConfigError(f"links: delay_s = {self.delay_s!r}: must be a time in 0 .. {MAX_DELAY_S:g} s")
        if self.fail_time_s is not None and not (math.isfinite(self.fail_time_s) and self.fail_time_s >= 0.0):
            raise ConfigError(f"links: fail_time_s = {self.fail_time_s!r}: must be a time >= 0 [s] (None: never)")

    def delay_ticks(self, dt: float, where: str) -> int:
        """The delay in control ticks of ``dt`` [s]; a delay that is no whole number of ticks is refused."""
        ticks = self.delay_s / dt
        whole = round(ticks)
        if abs(ticks - whole) > 1e-9 * max(1.0, ticks):
            raise ConfigError(
                f"links: {where}: delay_s = {self.delay_s:g} is {ticks:.6g} control ticks of {dt:g} s; "
                "it must be a whole number of ticks"
            )
        return int(whole)

    def fail_tick(self, dt: float) -> int:
        """The first tick k with k dt >= fail_time_s (:data:`NEVER` if it never fails)."""
        if self.fail_time_s is None:
            return NEVER
        return max(0, math.ceil(self.fail_time_s / dt - 1e-9))


Sender = int | str


@dataclass(frozen=True)
class LinkParams:
    """The links of a flight: ``all_edges`` for every channel, ``edges`` overriding it per channel.

    Attributes:
        all_edges: the link of every channel without an override.
        edges: {(sender, receiver): link}, sender :data:`LEADER` or a follower number 1..n, receiver a
            follower number 1..n (numbered as in the scenario files); the channel must exist in the
            graph.  An override replaces the whole :class:`LinkSpec` of its channel.
    """

    all_edges: LinkSpec = LinkSpec()
    edges: Mapping[tuple[Sender, int], LinkSpec] = field(default_factory=dict)

    def link(self, sender: Sender, receiver: int) -> LinkSpec:
        """The link of channel sender -> receiver (1-based; sender :data:`LEADER` for the leader)."""
        return self.edges.get((sender, receiver), self.all_edges)


# ------------------------------------------------------------------------------------------------
# What the kernel reads and writes
# ------------------------------------------------------------------------------------------------


class LinkRecord(NamedTuple):
    """The channels as :func:`transmit` reads them, C channels, grouped by receiver.

    Receiver i's channels are ``channels_of[i]:channels_of[i + 1]``: its leader channel first if it is
    pinned, then its in-edges in CSR order (the order of its draws).

    Attributes:
        receiver: int64 (C,), the receiving follower (0-based).
        sender: int64 (C,), the sending follower (0-based) or :data:`LEADER_SENDER`.
        slot: int64 (C,), where the message is kept: the in-edge e of ``inbox.messages[:, :, e]``, or
            the receiver i of ``inbox.leader[:, :, i]`` for a leader channel.
        delay_ticks: int64 (C,), the delay D [ticks] >= 0.
        fail_tick: int64 (C,), the first tick at which nothing arrives (:data:`NEVER`: never).
        p_good_to_bad, p_bad_to_good, loss_good, loss_bad: float64 (C,), the chain.
        stationary_bad: float64 (C,), pi_B.
        channels_of: int64 (n + 1,), receiver i's channels (above).
    """

    receiver: np.ndarray
    sender: np.ndarray
    slot: np.ndarray
    delay_ticks: np.ndarray
    fail_tick: np.ndarray
    p_good_to_bad: np.ndarray
    p_bad_to_good: np.ndarray
    loss_good: np.ndarray
    loss_bad: np.ndarray
    stationary_bad: np.ndarray
    channels_of: np.ndarray


class LinkState(NamedTuple):
    """What :func:`transmit` writes: the messages in flight, the chains, the counters and the log.

    Attributes:
        ring_value: float64 (C, R, 2, 2) [channel, slot, level, axis], messages in flight (R = max D + 1).
        ring_sent: float64 (C, R), their send times [s].
        ring_full: bool (C, R), a deliverable message is in the slot.
        bad: bool (C,), the chain is in B.
        losing: bool (C,), the channel's last decided message was lost (a burst is open).
        heard_any: bool (C,), the channel has delivered at least once.
        sent, lost, blocked, delivered: int64 (C,), messages sent, lost by the loss model, blocked by
            the failure, delivered; ``sent - lost - blocked - delivered`` are in flight.
        bursts: int64 (C,), runs of consecutive losses (a blocked message neither opens nor closes one).
        next_tick: int64 (1,), the tick :func:`transmit` expects next.
        draws_first: int64 (1,), the tick of row 0 of the draws.
        log: (n,) :data:`LINK_LOG_DTYPE`, this tick's per-follower numbers.
    """

    ring_value: np.ndarray
    ring_sent: np.ndarray
    ring_full: np.ndarray
    bad: np.ndarray
    losing: np.ndarray
    heard_any: np.ndarray
    sent: np.ndarray
    lost: np.ndarray
    blocked: np.ndarray
    delivered: np.ndarray
    bursts: np.ndarray
    next_tick: np.ndarray
    draws_first: np.ndarray
    log: np.ndarray


# ------------------------------------------------------------------------------------------------
# The kernel
# ------------------------------------------------------------------------------------------------


@jit
def draws_cover(k: int, state: LinkState, draws: np.ndarray) -> bool:
    """True if the draws hold tick k (else :meth:`LinkModel.refill` (k) first)."""
    row = k - state.draws_first[0]
    return 0 <= row < draws.shape[0]


@jit
def _chain_step(c: int, k: int, u: float, record: LinkRecord, state: LinkState) -> bool:
    """The chain's state for tick k (the stationary start at tick 0, else one step); True = B."""
    if k == 0:
        bad = u < record.stationary_bad[c]
    elif state.bad[c]:
        bad = not (u < record.p_bad_to_good[c])
    else:
        bad = u < record.p_good_to_bad[c]
    state.bad[c] = bad
    return bad


class LinkArrays(NamedTuple):
    """What :func:`transmit` reads and writes of a :class:`LinkModel`: the channels, their draws, the state.  Any
    record with these three fields will do (the compiled loop's is
    :class:`testbed.conditions.flight_conditions.LinksRecord`)."""

    record: LinkRecord
    draws: np.ndarray  #: float64 (ticks, C, N_DRAWS), the draws of ticks ``state.draws_first[0]`` on
    state: LinkState


class Messages(NamedTuple):
    """The messages :func:`transmit` reads (the estimates broadcast) and writes (what each follower heard).  Any
    record with these fields will do: :class:`controller.formation_controller.ControllerBuffers` is one."""

    estimate: np.ndarray  #: float64 (2, 2, n) [level, axis, follower], the estimates broadcast at t
    inbox: Inbox  #: what each follower heard (written here)


class HasLinkArrays(Protocol):
    """A record with the fields of :class:`LinkArrays` (what :func:`transmit` takes; numba compiles it per type)."""

    @property
    def record(self) -> LinkRecord: ...
    @property
    def draws(self) -> np.ndarray: ...
    @property
    def state(self) -> LinkState: ...


class HasMessages(Protocol):
    """A record with the fields of :class:`Messages` (what :func:`transmit` takes)."""

    @property
    def estimate(self) -> np.ndarray: ...
    @property
    def inbox(self) -> Inbox: ...


@jit
def _send(
    c: int, k: int, t: float, message: np.ndarray, draws_row: np.ndarray, record: LinkRecord, state: LinkState
) -> None:
    """Channel c sends ``message`` (2, 2) at tick k, time t: lost, blocked or put in flight."""
    delay = record.delay_ticks[c]
    bad = _chain_step(c, k, draws_row[c, CHAIN_DRAW], record, state)
    lost = draws_row[c, LOSS_DRAW] < (record.loss_bad[c] if bad else record.loss_good[c])
    slot = k % (delay + 1)
    state.ring_full[c, slot] = False
    state.sent[c] += 1
    if k + delay >= record.fail_tick[c]:
        state.blocked[c] += 1
    elif lost:
        state.lost[c] += 1
        if not state.losing[c]:
            state.bursts[c] += 1
        state.losing[c] = True
    else:
        state.losing[c] = False
        for level in range(N_LEVELS):
            for axis in range(N_AXES):
                state.ring_value[c, slot, level, axis] = message[level, axis]
        state.ring_sent[c, slot] = t
        state.ring_full[c, slot] = True


@jit
def _keep(value: np.ndarray, sent: float, heard: np.ndarray, heard_sent: np.ndarray, where: int) -> None:
    """``heard[:, :, where]`` = ``value`` (2, 2), ``heard_sent[where]`` = ``sent``."""
    for level in range(N_LEVELS):
        for axis in range(N_AXES):
            heard[level, axis, where] = value[level, axis]
    heard_sent[where] = sent


@jit
def _receive(
    c: int,
    k: int,
    t: float,
    own: np.ndarray,
    record: LinkRecord,
    state: LinkState,
    heard: np.ndarray,
    heard_sent: np.ndarray,
) -> bool:
    """Channel c delivers the message sent D ticks ago, if any and newer than the one kept; until its
    first delivery the receiver's own estimate ``own`` (2, 2) stands in (sent now).  True if delivered."""
    delay = record.delay_ticks[c]
    where = record.slot[c]
    delivered = False
    if k >= delay:
        slot = (k - delay) % (delay + 1)
        if state.ring_full[c, slot]:
            state.ring_full[c, slot] = False
            sent = state.ring_sent[c, slot]
            if not state.heard_any[c] or sent > heard_sent[where]:
                _keep(state.ring_value[c, slot], sent, heard, heard_sent, where)
                state.heard_any[c] = True
                state.delivered[c] += 1
                delivered = True
    if not state.heard_any[c]:
        _keep(own, t, heard, heard_sent, where)
    return delivered


@jit
def transmit(k: int, t: float, leader: np.ndarray, links: HasLinkArrays, messages: HasMessages) -> None:
    """Tick k of every channel (module docstring): send, deliver, and fill what each follower heard.

    Args:
        k: the tick, 0, 1, 2, ... each once in order (refused otherwise); the draws must cover it
            (:func:`draws_cover`).
        t: its time [s] on the controller's clock (``controller_tick``'s t_rel): the send time stamped
            on this tick's messages.
        leader: float64 (2, 2) [level, axis], the leader's broadcast at t.
        links: the channels, their draws and state (:class:`LinkArrays`: a :class:`LinkModel`'s).
        messages: the estimates broadcast at t, and where what was heard goes (:class:`Messages`: the
            controller's buffers).
    """
    record, draws, state = links.record, links.draws, links.state
    estimate, inbox = messages.estimate, messages.inbox
    heard, heard_sent, heard_leader, heard_leader_sent = inbox.messages, inbox.sent, inbox.leader, inbox.leader_sent
    if k != state.next_tick[0]:
        raise ValueError("links: transmit must be called for ticks 0, 1, 2, ... in order, each once")
    row = k - state.draws_first[0]
    if not (0 <= row < draws.shape[0]):
        raise ValueError("links: the draws do not cover this tick; call LinkModel.refill(k) first")
    draws_row = draws[row]
    n = estimate.shape[2]
    for i in range(n):
        own = estimate[:, :, i]
        delivered = 0
        waiting = 0
        age_max = math.nan
        leader_age = math.nan
        for c in range(record.channels_of[i], record.channels_of[i + 1]):
            j = record.sender[c]
            is_leader = j == LEADER_SENDER
            _send(c, k, t, leader if is_leader else estimate[:, :, j], draws_row, record, state)
            if is_leader:
                got = _receive(c, k, t, own, record, state, heard_leader, heard_leader_sent)
                sent = heard_leader_sent[record.slot[c]]
            else:
                got = _receive(c, k, t, own, record, state, heard, heard_sent)
                sent = heard_sent[record.slot[c]]
            delivered += 1 if got else 0
            if not state.heard_any[c]:
                waiting += 1
                continue
            age = t - sent
            if not age <= age_max:  # also replaces the NaN start
                age_max = age
            if is_leader:
                leader_age = age
        log = state.log[i]
        log["link_delivered"] = delivered
        log["link_waiting"] = waiting
        log["link_age_max_s"] = age_max
        log["link_leader_age_s"] = leader_age
    state.next_tick[0] = k + 1


# ------------------------------------------------------------------------------------------------
# The owner
# ------------------------------------------------------------------------------------------------


def _channels(graph: GraphRecord, params: LinkParams, dt: float) -> tuple[LinkRecord, list[tuple[Sender, int]]]:
    """The record of every channel, and each channel's (sender, receiver) name, 1-based."""
    n = graph.degree.shape[0]
    rows: list[tuple[int, int, int, LinkSpec]] = []  # receiver, sender, slot, link
    names: list[tuple[Sender, int]] = []
    channels_of = np.zeros(n + 1, np.int64)
    for i in range(n):
        if graph.pinning[i] > 0.0:
            rows.append((i, LEADER_SENDER, i, params.link(LEADER, i + 1)))
            names.append((LEADER, i + 1))
        for e in range(int(graph.indptr[i]), int(graph.indptr[i + 1])):
            j = int(graph.indices[e])
            rows.append((i, j, e, params.link(j + 1, i + 1)))
            names.append((j + 1, i + 1))
        channels_of[i + 1] = len(rows)
    known = set(names)
    for key in params.edges:
        if key not in known:
            raise ConfigError(
                f"links: edges[{key!r}]: the graph has no channel {key[0]} -> {key[1]} (keys are (sender, receiver), "
                f"sender {LEADER!r} or a follower number 1..{n}, receiver a follower that hears it)"
            )
    chains = [(link.loss.chain() if link.loss is not None else BernoulliLoss(0.0).chain()) for *_, link in rows]

    def column(values: list, dtype: type) -> np.ndarray:
        return np.array(values, dtype=dtype).reshape(len(rows))

    record = LinkRecord(
        receiver=column([r[0] for r in rows], np.int64),
        sender=column([r[1] for r in rows], np.int64),
        slot=column([r[2] for r in rows], np.int64),
        delay_ticks=column([r[3].delay_ticks(dt, f"channel {s} -> {q}") for r, (s, q) in zip(rows, names)], np.int64),
        fail_tick=column([r[3].fail_tick(dt) for r in rows], np.int64),
        p_good_to_bad=column([g.p_good_to_bad for g in chains], np.float64),
        p_bad_to_good=column([g.p_bad_to_good for g in chains], np.float64),
        loss_good=column([g.loss_good for g in chains], np.float64),
        loss_bad=column([g.loss_bad for g in chains], np.float64),
        stationary_bad=column([g.stationary_bad for g in chains], np.float64),
        channels_of=channels_of,
    )
    return record, names


def _new_state(record: LinkRecord, n: int) -> LinkState:
    c = record.receiver.shape[0]
    r = int(record.delay_ticks.max(initial=0)) + 1
    return LinkState(
        ring_value=np.zeros((c, r, N_LEVELS, N_AXES)),
        ring_sent=np.zeros((c, r)),
        ring_full=np.zeros((c, r), np.bool_),
        bad=np.zeros(c, np.bool_),
        losing=np.zeros(c, np.bool_),
        heard_any=np.zeros(c, np.bool_),
        sent=np.zeros(c, np.int64),
        lost=np.zeros(c, np.int64),
        blocked=np.zeros(c, np.int64),
        delivered=np.zeros(c, np.int64),
        bursts=np.zeros(c, np.int64),
        next_tick=np.zeros(1, np.int64),
        draws_first=np.zeros(1, np.int64),
        log=np.zeros(n, LINK_LOG_DTYPE),
    )


def _ratio(a: int, b: int) -> float:
    return a / b if b > 0 else math.nan


class LinkModel:
    """The links of one flight: the channels, their random streams, the messages in flight and the counters.

    Args:
        graph: the communication graph (or its record).
        params: the links.
        n: number of followers (must match the graph).
        seed: the scenario's seed (>= 0); receiver i draws from ``stream(seed, "links", i)``.
        dt: control period [s].
        chunk_ticks: ticks of draws held at a time (the draws do not depend on it).

    Attributes:
        record: :class:`LinkRecord`, the channels (read-only for the kernel).
        state: :class:`LinkState`.
        draws: float64 (chunk_ticks, C, N_DRAWS), the draws of ticks ``state.draws_first[0]`` on; refilled in
            place (a compiled loop may hold it).
        channel_names: ((sender, receiver), ...) of each channel, 1-based, sender :data:`LEADER` or a number.
    """

    def __init__(
        self,
        graph: CommunicationGraph | GraphRecord,
        params: LinkParams,
        n: int,
        seed: int,
        dt: float,
        chunk_ticks: int = 1000,
    ) -> None:
        rec = graph.record() if isinstance(graph, CommunicationGraph) else graph
        if rec.degree.shape[0] != n:
            raise ConfigError(f"links: the graph has {rec.degree.shape[0]} followers, the flight {n}")
        if not (math.isfinite(dt) and dt > 0.0):
            raise ConfigError(f"links: dt = {dt!r}: must be > 0 [s]")
        if not (isinstance(chunk_ticks, (int, np.integer)) and chunk_ticks >= 1):
            raise ConfigError(f"links: chunk_ticks = {chunk_ticks!r}: must be an integer >= 1")
        self.n, self.dt, self.params = n, float(dt), params
        self.record, names = _channels(rec, params, self.dt)
        self.channel_names: tuple[tuple[Sender, int], ...] = tuple(names)
        self.state = _new_state(self.record, n)
        self.draws = np.zeros((int(chunk_ticks), self.record.receiver.shape[0], N_DRAWS))
        self._streams = [stream(seed, "links", i) for i in range(n)]
        self._next_draw_tick = 0
        self.refill(0)

    @property
    def arrays(self) -> LinkArrays:
        """The record, draws and state, as :func:`transmit` takes them (the same arrays, no copy)."""
        return LinkArrays(self.record, self.draws, self.state)

    @property
    def n_channels(self) -> int:
        return int(self.record.receiver.shape[0])

    def refill(self, k0: int) -> None:
        """Draw ticks k0 .. k0 + chunk_ticks - 1 into :attr:`draws`; k0 must be the first tick not drawn yet."""
        if k0 != self._next_draw_tick:
            raise ValueError(
                f"links: refill({k0}): the next tick to draw is {self._next_draw_tick} (draws go in order)"
            )
        ticks = self.draws.shape[0]
        first = self.record.channels_of
        for i, rng in enumerate(self._streams):
            a, b = int(first[i]), int(first[i + 1])
            if b > a:
                self.draws[:, a:b, :] = rng.random((ticks, b - a, N_DRAWS))
        self.state.draws_first[0] = k0
        self._next_draw_tick = k0 + ticks

    def transmit(self, k: int, t: float, estimate: np.ndarray, leader: np.ndarray, buffers: ControllerBuffers) -> None:
        """Tick k from Python (refills when the draws run out): :func:`transmit` into the controller's buffers."""
        if not draws_cover(k, self.state, self.draws):
            self.refill(k)
        messages = Messages(estimate, buffers.inbox)
        transmit(k, float(t), leader, self.arrays, messages)

    def statistics(self) -> dict:
        """Packet statistics per channel and in total.

        Returns:
            {"channels": [{"sender", "receiver", "sent", "delivered", "lost", "blocked", "in_flight",
            "loss_rate", "mean_burst_length"}, ...], "total": {the same counts and rates}}, with
            loss_rate = lost / (sent - blocked) (the loss model's rate over the messages it decided) and
            mean_burst_length = lost / bursts [messages] (NaN where undefined).
        """
        s = self.state

        def entry(idx: np.ndarray | slice) -> dict:
            sent, lost, blocked = int(s.sent[idx].sum()), int(s.lost[idx].sum()), int(s.blocked[idx].sum())
            delivered, bursts = int(s.delivered[idx].sum()), int(s.bursts[idx].sum())
            return {
                "sent": sent,
                "delivered": delivered,
                "lost": lost,
                "blocked": blocked,
                "in_flight": sent - lost - blocked - delivered,
                "loss_rate": _ratio(lost, sent - blocked),
                "mean_burst_length": _ratio(lost, bursts),
            }

        channels = [
            {"sender": sender, "receiver": receiver, **entry(slice(c, c + 1))}
            for c, (sender, receiver) in enumerate(self.channel_names)
        ]
        return {"channels": channels, "total": entry(slice(None))}
