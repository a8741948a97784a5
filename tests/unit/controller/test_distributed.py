"""Distributed means it: follower i's commands depend only on its own state and on what its
graph in-neighbours send.  Disturbing a follower from which no directed path reaches i leaves
i's commands bit-identical; disturbing one that does reach i changes them.  The same kernel runs
compiled and, in the CI lane with NUMBA_DISABLE_JIT=1, as plain Python."""

import functools

import numpy as np
import pytest

from controller.formation_controller import ControllerParams, FormationController, LeaderBroadcast, Measurements
from controller.nominal_model import NominalAirframe
from controller.observer import CommunicationGraph
from controller.position_error import SlotGeometry
from testbed.conditions.links import LEADER, BernoulliLoss, GilbertElliottLoss, LinkModel, LinkParams, LinkSpec

# Aerosonde numbers (Beard & McLain); any plausible airframe serves this structural test.
NOMINAL = NominalAirframe(
    mass_kg=13.5,
    iyy_kg_m2=1.135,
    wing_area_m2=0.55,
    chord_m=0.18994,
    CL0=0.28,
    CL_alpha=3.45,
    CL_q=0.0,
    CL_de=-0.36,
    CD_p=0.0437,
    k_induced=0.0232,
    Cm0=-0.02338,
    Cm_alpha=-0.38,
    Cm_q=-3.6,
    Cm_de=-0.5,
    density_kg_m3=1.19,
    gravity_mps2=9.78,
)
STARTS = np.array([[-8.0, -8.0], [-10.0, 4.0], [-12.0, 3.0], [-9.0, 12.0]])
SLOTS = np.array([[2.5, -5.0], [2.5, 5.0], [-2.5, 0.0], [-2.5, 10.0]])
LEADER0 = np.array([10.0, 0.0])
# leader -> 1, 1 -> 2, 1 -> 3, 3 -> 4: from 2 nothing is reachable, from 3 only 4.
GRAPH = CommunicationGraph.from_edges(4, pinned=[1], edges=[(1, 2), (1, 3), (3, 4)])
DT = 0.01


def leader(t):
    return LeaderBroadcast(
        LEADER0 + np.array([30.0 * t, 0.5 * (1 - np.cos(0.2 * t))]), np.array([30.0, 0.1 * np.sin(0.2 * t)])
    )


def fly(disturb=None, ticks=200, links=None):
    """Run the controller on kinematic followers (each moves at 30 m/s level); return commands (ticks, 2, n).

    ``links``: None = perfect links (the controller hears the broadcasts itself); else the
    :class:`testbed.conditions.links.LinkParams` of a link model that fills what each follower heard before each
    tick."""
    ctl = FormationController(
        ControllerParams(),
        NOMINAL,
        SlotGeometry(STARTS - LEADER0 - SLOTS, np.full(4, 0.5)),
        SLOTS,
        GRAPH,
        DT,
        external_links=links is not None,
    )
    ctl.reset(0.0, leader(0.0), np.full(4, 14.0), np.full(4, -0.077))
    model = None if links is None else LinkModel(GRAPH, links, 4, seed=5, dt=DT, chunk_ticks=64)
    x, z = STARTS[:, 0].copy(), STARTS[:, 1].copy()
    out = []
    for k in range(ticks):
        t = k * DT
        meas = Measurements(
            x=x.copy(), z=z.copy(), V=np.full(4, 30.0), gamma=np.zeros(4), alpha=np.full(4, 0.04), q=np.zeros(4)
        )
        if disturb is not None:
            disturb(k, ctl, meas)
        if model is not None:  # the messages of this tick, sent, delayed, lost, before the controller's tick
            model.transmit(k, t, ctl.buffers.estimate, leader(t).as_array(), ctl.buffers)
        cmd, _ = ctl.update(t, meas, leader(t))
        out.append(np.stack([cmd.thrust_n, cmd.elevator_rad]))
        x += 30.0 * DT
    return np.array(out)


def perturb_estimate(follower):
    def disturb(k, ctl, meas):
        if k == 20:  # corrupt what this follower knows of the leader (and therefore broadcasts)
            pos, vel = ctl.leader_estimate
            pos[follower] += [3.0, -2.0]
            ctl.set_leader_estimate(pos, vel)

    return disturb


def perturb_state(follower):
    def disturb(k, ctl, meas):
        if k >= 20:
            meas.z[follower] += 1.5
            meas.V[follower] -= 2.0

    return disturb


@functools.cache
def undisturbed():
    return fly()


# Late and lossy links: 30 ms everywhere, Bernoulli loss on the follower edges, bursts from the leader,
# and 1 -> 3 failing at 1 s.
LOSSY = LinkParams(
    LinkSpec(delay_s=0.03, loss=BernoulliLoss(0.2)),
    {
        (LEADER, 1): LinkSpec(delay_s=0.02, loss=GilbertElliottLoss(0.05, 0.3)),
        (1, 3): LinkSpec(delay_s=0.03, loss=BernoulliLoss(0.1), fail_time_s=1.0),
    },
)


@functools.cache
def undisturbed_lossy():
    return fly(links=LOSSY)


CASES = [(0, perturb_estimate), (1, perturb_estimate), (2, perturb_estimate), (3, perturb_estimate),
         (0, perturb_state), (1, perturb_state), (2, perturb_state)]  # fmt: skip


@pytest.mark.parametrize("lossy", [False, True], ids=["perfect links", "late and lossy links"])
@pytest.mark.parametrize("disturbed, make", CASES)
def test_commands_change_only_where_a_path_reaches(disturbed, make, lossy):
    # With the link model active too: a follower's draws come from its own stream, so what it hears from the
    # others is disturbed only through the values that reach it.
    cmds = fly(make(disturbed), links=LOSSY if lossy else None)
    base = undisturbed_lossy() if lossy else undisturbed()
    reached = {disturbed, *GRAPH.reachable_from(disturbed)} if make is perturb_estimate else {disturbed}
    for i in range(4):
        same = np.array_equal(cmds[:, :, i], base[:, :, i])
        if i in reached:
            assert not same, f"follower {i + 1} should feel the disturbance of {disturbed + 1}"
        else:
            assert same, f"follower {i + 1} changed although {disturbed + 1} cannot reach it"


def test_the_graph_is_the_one_described():
    assert GRAPH.reachable_from(1) == () and set(GRAPH.reachable_from(2)) == {3}
    assert set(GRAPH.reachable_from(0)) == {1, 2, 3}


def test_a_link_model_with_perfect_links_gives_the_same_commands_bit_for_bit():
    np.testing.assert_array_equal(fly(links=LinkParams()), undisturbed())


def test_links_into_a_follower_change_only_the_followers_it_reaches():
    # Losing messages on 1 -> 3 changes follower 3 and follower 4 (3 -> 4), not 1 or 2.
    worse = LinkParams(LOSSY.all_edges, {**LOSSY.edges, (1, 3): LinkSpec(delay_s=0.03, loss=BernoulliLoss(0.6))})
    cmds, base = fly(links=worse), undisturbed_lossy()
    same = [np.array_equal(cmds[:, :, i], base[:, :, i]) for i in range(4)]
    assert same == [True, True, False, False]
    assert not np.array_equal(base, undisturbed())  # the lossy links do change the flight
