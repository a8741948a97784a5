"""Tests of controller.position_law (eq. 23 with g_ip of eq. 18).

The law is a scalar kernel for one follower (:func:`paper_position_command`); :func:`_commands`
calls it follower by follower and :func:`_stack` gathers a field of the results into an array.
Both lanes run this file: compiled, and with NUMBA_DISABLE_JIT=1 (plain Python).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controller.errors import ConfigError
from controller.position_error import SlotGeometry, jacobian_singular_points
from controller.position_law import (
    FollowerKinematics,
    PositionCommand,
    PositionLawParams,
    PositionTerms,
    bound_relative_velocity,
    paper_position_command,
    position_lyapunov_rate,
    section_terms,
    sig_vector,
    virtual_commands,
)
from controller.prescribed_performance import PerformanceBoundParams, envelope, performance_bound

P0 = np.array([[-8.0, -8.0], [-10.0, 4.0], [-12.0, 3.0], [-9.0, 12.0]])
D_IL = np.array([[2.5, -5.0], [2.5, 5.0], [-2.5, 0.0], [-2.5, 10.0]])
PL0 = np.array([10.0, 0.0])
GEO = SlotGeometry(P0 - PL0 - D_IL, np.full(4, 0.5))
PERF = PerformanceBoundParams()
PERF_REC = PERF.record()
V = np.full(4, 30.0)
GAMMA = np.zeros(4)


def leader_position(t: float) -> np.ndarray:
    """p_l(t) of Section 4: p_l(0) = [10, 0], p_l_dot = [30, 0.1 sin(0.2 t)]."""
    return PL0 + np.array([30.0 * t, 0.5 * (1.0 - np.cos(0.2 * t))])


def leader_velocity(t: float) -> np.ndarray:
    return np.array([30.0, 0.1 * np.sin(0.2 * t)])


# -- the scalar kernel, follower by follower -------------------------------------------------------


def _commands(
    t: float,
    e: np.ndarray,
    p_d_dot: np.ndarray,
    speed: np.ndarray,
    gamma: np.ndarray,
    params: PositionLawParams = PositionLawParams(),
    geo: SlotGeometry = GEO,
) -> list[PositionCommand]:
    """paper_position_command for every follower i at e_ip = e[i], p_dot_id = p_d_dot[i]."""
    geo_rec, law_rec = geo.record(), params.record()
    return [
        paper_position_command(
            i,
            FollowerKinematics(
                float(e[i, 0]),
                float(e[i, 1]),
                float(p_d_dot[i, 0]),
                float(p_d_dot[i, 1]),
                float(speed[i]),
                float(gamma[i]),
            ),
            float(t),
            geo_rec,
            PERF_REC,
            law_rec,
        )
        for i in range(geo.n)
    ]


_VECTORS = {"u": ("u_x", "u_z"), "u_raw": ("u_raw_x", "u_raw_z"), "p_dot_des": ("p_dot_des_x", "p_dot_des_z")}


def _field(command: PositionCommand, name: str):
    if name in _VECTORS:
        return [getattr(command, f) for f in _VECTORS[name]]
    if name in PositionCommand._fields:
        return getattr(command, name)
    terms = command.terms
    if name == "S":
        return [terms.S_x, terms.S_z]
    if name == "mu":
        return [[terms.mu.m00, terms.mu.m01], [terms.mu.m10, terms.mu.m11]]
    return getattr(terms, name)


def _stack(commands: list[PositionCommand], name: str) -> np.ndarray:
    """A field of the commands (or of their terms) stacked over followers: (n,), (n, 2) or (n, 2, 2).

    ``u``, ``u_raw``, ``p_dot_des``, ``S`` are the (x, z) pairs, ``mu`` the 2 x 2 matrix."""
    return np.array([_field(c, name) for c in commands])


def _lyapunov_rate(command: PositionCommand, i: int, u: np.ndarray, geo: SlotGeometry = GEO) -> float:
    """dV_i1/dt of follower i for the relative velocity u = p_dot_i - p_dot_id."""
    return position_lyapunov_rate(
        command.terms,
        geo.b_lateral[i, 0],
        geo.b_lateral[i, 1],
        float(u[0]),
        float(u[1]),
        command.varpi,
        command.varpi_dot,
    )


def _lyapunov(
    t: float, e: np.ndarray, params: PositionLawParams = PositionLawParams(), geo: SlotGeometry = GEO
) -> np.ndarray:
    """V_i1 (22) of every follower at e_ip = e[i] and time t, from the state alone, shape (n,)."""
    varpi, geo_rec = performance_bound(float(t), PERF_REC), geo.record()
    limit = params.envelope_ratio_limit
    return np.array(
        [section_terms(float(e[i, 0]), float(e[i, 1]), i, geo_rec, varpi, limit).lyapunov for i in range(geo.n)]
    )


def _state(l1: np.ndarray, lateral_fraction: np.ndarray, t: float, geo: SlotGeometry = GEO) -> np.ndarray:
    """e_ip with along-track error l1 and lateral error = fraction * c varpi(t)."""
    varpi = performance_bound(float(t), PERF_REC)
    W = np.array([envelope(c, varpi) for c in geo.c.tolist()])
    return l1[:, None] * geo.b_along + (lateral_fraction * W)[:, None] * geo.b_lateral


def test_table1_magnitudes_at_t0_match_paper_notes() -> None:
    # paper-notes.md: with printed gains, c = 0.5 m, r = 7/9, |u| is 1.4e4..3.4e4 m/s and
    # |gamma_bar| up to 3.3 rad; without k15, V_bar ~ 120-150 m/s.
    pd = PL0 + D_IL
    pdd = np.tile(leader_velocity(0.0), (4, 1))
    res = _commands(0.0, P0 - pd, pdd, V, GAMMA)
    speed = np.linalg.norm(_stack(res, "u_raw"), axis=1)
    assert np.all((speed > 1.35e4) & (speed < 3.45e4))
    assert np.max(np.abs(_stack(res, "flight_path_command"))) == pytest.approx(3.263, abs=1e-3)
    res = _commands(0.0, P0 - pd, pdd, V, GAMMA, PositionLawParams(k15=0.0))
    speed_command = _stack(res, "speed_command")
    assert np.all((speed_command > 119.0) & (speed_command < 152.0))
    np.testing.assert_allclose(_stack(res, "l"), 0.0, atol=1e-12)
    np.testing.assert_allclose(_stack(res, "eps"), 0.0, atol=1e-12)


def test_command_types_and_record() -> None:
    # The kernel returns the NamedTuples (boxed back into the classes when compiled).
    res = _commands(0.0, P0 - PL0 - D_IL, np.tile(leader_velocity(0.0), (4, 1)), V, GAMMA)
    assert all(type(c) is PositionCommand and type(c.terms) is PositionTerms for c in res)
    rec = PositionLawParams(sig_mode="norm", mu_inverse="scale").record()
    assert rec.sig_norm is True and rec.mu_exact is False and rec.max_relative_speed == math.inf
    assert PositionLawParams(max_relative_speed=4.0).record().max_relative_speed == 4.0


def test_inversion_of_g_ip() -> None:
    # (18) with g_ip = diag(cos gamma, V): g_ip [V_bar, gamma_bar] = p_dot_des (rounding only).
    rng = np.random.default_rng(3)
    speed = rng.uniform(20, 40, 4)
    gamma = rng.uniform(-0.3, 0.3, 4)
    e = _state(rng.uniform(-20, 0, 4), rng.uniform(-0.5, 0.5, 4), 1.0)
    res = _commands(1.0, e, np.zeros((4, 2)), speed, gamma, PositionLawParams(k15=0.0))
    p_dot_des = _stack(res, "p_dot_des")
    np.testing.assert_allclose(_stack(res, "speed_command") * np.cos(gamma), p_dot_des[:, 0], rtol=1e-14)
    np.testing.assert_allclose(_stack(res, "flight_path_command") * speed, p_dot_des[:, 1], rtol=1e-14)
    for i in range(4):
        assert virtual_commands(p_dot_des[i, 0], p_dot_des[i, 1], speed[i], gamma[i]) == (
            res[i].speed_command,
            res[i].flight_path_command,
        )


def test_norm_sig_keeps_command_on_the_line_elementwise_does_not() -> None:
    # On the line (l = 0), S is parallel to b1' and mu b1' = (f + tau sech^2 l1 l1) b1', so with
    # sig_mode="norm" the relative command is parallel to b1' (cross product ~ rounding); the
    # printed element-wise sig turns it off the line for a generic b.
    e = _state(np.array([-15.0, -10.0, -5.0, -4.0]), np.zeros(4), 0.0)
    for mode, off_line in (("norm", False), ("elementwise", True)):
        u = _stack(_commands(0.0, e, np.zeros((4, 2)), V, GAMMA, PositionLawParams(sig_mode=mode)), "u")
        sine = (u[:, 0] * GEO.b_along[:, 1] - u[:, 1] * GEO.b_along[:, 0]) / np.linalg.norm(u, axis=1)
        if off_line:
            assert np.all(np.abs(sine) > 1e-3)
        else:
            np.testing.assert_allclose(sine, 0.0, atol=1e-12)


def test_max_relative_speed_bounds_norm_and_keeps_direction() -> None:
    e = _state(np.array([-20.0, -8.0, -3.0, -0.1]), np.array([0.3, -0.6, 0.9, 0.0]), 2.0)
    pdd = np.tile(leader_velocity(2.0), (4, 1))
    free = _stack(_commands(2.0, e, pdd, V, GAMMA), "u")
    capped_res = _commands(2.0, e, pdd, V, GAMMA, PositionLawParams(max_relative_speed=5.0))
    capped = _stack(capped_res, "u")
    norm = np.linalg.norm(capped, axis=1)
    assert np.all(norm <= 5.0 * (1 + 1e-15))
    np.testing.assert_array_equal(_stack(capped_res, "speed_limited"), np.linalg.norm(free, axis=1) > 5.0)
    cosine = np.einsum("ij,ij->i", capped, free) / (norm * np.linalg.norm(free, axis=1))
    np.testing.assert_allclose(cosine, 1.0, rtol=1e-14)
    np.testing.assert_allclose(_stack(capped_res, "p_dot_des") - pdd, capped, rtol=1e-14)
    # The unbounded command is the free one; the kernel that bounds it leaves short vectors alone.
    np.testing.assert_array_equal(_stack(capped_res, "u_raw"), free)
    assert bound_relative_velocity(3.0, -4.0, 5.0) == (3.0, -4.0, False)
    assert bound_relative_velocity(3.0, -4.0, math.inf) == (3.0, -4.0, False)


def test_sig_vector_modes() -> None:
    v = np.array([[3.0, -4.0], [0.0, 0.0], [-1e-3, 2e-3]])
    elementwise = np.array([sig_vector(x, z, 0.5, False) for x, z in v.tolist()])
    np.testing.assert_allclose(elementwise, np.sign(v) * np.sqrt(np.abs(v)), rtol=1e-15)
    out = np.array([sig_vector(x, z, 0.5, True) for x, z in v.tolist()])
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), np.sqrt(np.linalg.norm(v, axis=1)), rtol=1e-15)
    np.testing.assert_array_equal(out[1], [0.0, 0.0])


def test_lyapunov_rate_matches_time_difference_along_kinematic_point() -> None:
    # Independent truth: V_i1 (22) evaluated at t +- h along p(t) = p + (t - t0) p_dot_des,
    # p_d(t) = p_d + (t - t0) p_dot_d; central difference with h = 1e-6 s.  Truncation
    # h^2 |V'''| and rounding |V| 1e-16 / h ~ 1e-8 |V|: 1e-6 relative to max(|V_dot|, |V|).
    rng = np.random.default_rng(7)
    for mode in ("elementwise", "norm"):
        params = PositionLawParams(sig_mode=mode, k15=0.0)
        for _ in range(10):
            t0 = rng.uniform(0, 5)
            e = _state(rng.uniform(-20, 2, 4), rng.uniform(-0.9, 0.9, 4), t0)
            pd = rng.normal(size=(4, 2)) * 5
            pdd = rng.normal(size=(4, 2))
            res = _commands(t0, (pd + e) - pd, pdd, V, GAMMA, params)
            p_dot_des = _stack(res, "p_dot_des")
            analytic = np.array([_lyapunov_rate(res[i], i, p_dot_des[i] - pdd[i]) for i in range(4)])
            h = 1e-6
            vp = _lyapunov(t0 + h, (pd + e + h * p_dot_des) - (pd + h * pdd), params)
            vm = _lyapunov(t0 - h, (pd + e - h * p_dot_des) - (pd - h * pdd), params)
            lyapunov = _stack(res, "lyapunov")
            np.testing.assert_allclose(analytic, (vp - vm) / (2 * h), rtol=1e-6, atol=1e-6 * np.abs(lyapunov).max())
            np.testing.assert_allclose(lyapunov, _lyapunov(t0, (pd + e) - pd, params), rtol=1e-14)
            # (22): V_i1 = |S_ie|^2 / 2 + eps_i^2 / 2 of the logged terms.
            S, eps = _stack(res, "S"), _stack(res, "eps")
            np.testing.assert_allclose(lyapunov, 0.5 * np.sum(S * S, axis=1) + 0.5 * eps**2, rtol=1e-14)


@settings(max_examples=300, deadline=None)
@given(
    l1=st.floats(-25.0, 3.0),
    fraction=st.floats(-0.99, 0.99),
    t=st.floats(0.0, 10.0),
    follower=st.integers(0, 3),
)
def test_norm_sig_law_makes_lyapunov_decrease_where_mu_is_regular(
    l1: float, fraction: float, t: float, follower: int
) -> None:
    # With sig_mode="norm" every term of V_dot under exact tracking of p_dot_des is <= 0 where
    # det mu > 0 (module docstring of position_law); the sum is < 0 away from the slot.
    e = _state(np.full(4, l1), np.full(4, fraction), t)[follower]
    pd = leader_position(t) + D_IL[follower]
    pdd = leader_velocity(t)
    e = (pd + e) - pd
    kin = FollowerKinematics(float(e[0]), float(e[1]), float(pdd[0]), float(pdd[1]), 30.0, 0.0)
    res = paper_position_command(follower, kin, t, GEO.record(), PERF_REC, PositionLawParams(sig_mode="norm").record())
    if res.terms.mu_det <= 1e-9 or np.linalg.norm(e) < 1e-6:
        return
    u = np.array([res.p_dot_des_x, res.p_dot_des_z]) - pdd
    assert _lyapunov_rate(res, follower, u) < 0.0


def test_elementwise_sig_law_can_increase_lyapunov() -> None:
    # Finding: (38) drops the cross term -eps rho b' mu^-1 K(S); with element-wise sig K(S) is
    # not parallel to S and V_dot > 0 occurs at admissible points (|l| < c varpi, det mu > 0).
    rng = np.random.default_rng(0)
    positive = 0
    for _ in range(300):
        t = rng.uniform(0, 10)
        e = _state(rng.uniform(-25, 3, 4), rng.uniform(-0.999, 0.999, 4), t)
        res = _commands(t, e, np.zeros((4, 2)), V, GAMMA)
        p_dot_des = _stack(res, "p_dot_des")
        rate = np.array([_lyapunov_rate(res[i], i, p_dot_des[i]) for i in range(4)])
        positive += int(np.sum((rate > 0.0) & (_stack(res, "mu_det") > 0.0) & _stack(res, "inside_envelope")))
    assert positive > 0


def _fly_kinematic(
    geo: SlotGeometry, p0: np.ndarray, d: np.ndarray, params: PositionLawParams, t_end: float, dt: float
):
    """A point that follows p_dot_des exactly (explicit Euler), leader of Section 4.

    Returns V_i1, l1_i and inside_envelope of every step, each (steps, n)."""
    p = p0.copy()
    n = p0.shape[0]
    geo_rec, law_rec = geo.record(), params.record()
    steps = int(round(t_end / dt))
    lyap, l1, inside = np.empty((steps, n)), np.empty((steps, n)), np.empty((steps, n), dtype=bool)
    for k in range(steps):
        t = k * dt
        e = p - (leader_position(t) + d)
        pdd = leader_velocity(t)
        for i in range(n):
            kin = FollowerKinematics(float(e[i, 0]), float(e[i, 1]), float(pdd[0]), float(pdd[1]), 30.0, 0.0)
            res = paper_position_command(i, kin, t, geo_rec, PERF_REC, law_rec)
            lyap[k, i], l1[k, i], inside[k, i] = res.terms.lyapunov, res.terms.l1, res.terms.inside_envelope
            p[i, 0] += dt * res.p_dot_des_x
            p[i, 1] += dt * res.p_dot_des_z
    return lyap, l1, inside


def test_kinematic_point_reaches_slot_when_tau_is_small() -> None:
    # b = [-3, -1] m, c = 0.5 m: tau ~ 3.7 < 5.008, no singular point.  Exact tracking of (23)
    # with norm sig and a 10 m/s cap: V_i1 decreases at every step (measured largest increase
    # 2e-15, rounding; 1e-9 allowed), l stays in the envelope, and |e| < 1e-3 m by 3 s
    # (measured 7.6e-7 m; |e| <= |S| / f_min and f_min ~ m_l near the slot).
    d = np.array([[2.5, -5.0]])
    p0 = PL0 + d + np.array([[-3.0, -1.0]])
    geo = SlotGeometry(p0 - PL0 - d, np.array([0.5]))
    assert geo.tau[0] < 5.0
    params = PositionLawParams(sig_mode="norm", max_relative_speed=10.0)
    lyap, _, inside = _fly_kinematic(geo, p0, d, params, 3.0, 1e-3)
    assert np.all(np.diff(lyap[:, 0]) < 1e-9)
    assert inside.all()
    assert np.sqrt(2 * lyap[-1, 0]) / geo.m_l[0] < 1e-3


def test_kinematic_point_stalls_at_spurious_minimum_for_table1() -> None:
    # Finding: with Table 1 (tau 22-30) V_Sie has a local minimum on the approach line at
    # l1 = jacobian_singular_points[:, 0] (about -2.7 m); even exact tracking of (23) stops there.
    params = PositionLawParams(sig_mode="norm", max_relative_speed=10.0)
    _, l1, inside = _fly_kinematic(GEO, P0.copy(), D_IL, params, 3.0, 1e-3)
    roots = jacobian_singular_points(GEO)[:, 0]
    assert inside.all()
    # After 3 s every follower sits within 0.01 m of the root (measured 0.002-0.007 m, the Euler
    # step chattering across the singular mu), 2.6-2.8 m short of its slot.
    np.testing.assert_allclose(l1[-1], roots, atol=0.01)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(r=1.0),
        dict(r=9 / 7),
        dict(r=0.0),
        dict(sig_mode="vector"),
        dict(max_relative_speed=0.0),
        dict(k11=-1.0),
        dict(envelope_ratio_limit=1.0),
        dict(mu_inverse="pinv"),
    ],
)
def test_params_validation(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        PositionLawParams(**kwargs)


def test_envelope_violation_is_clipped_and_flagged() -> None:
    e = _state(np.array([-10.0, -10.0, -10.0, -10.0]), np.array([0.5, 1.0, 1.5, -3.0]), 0.0)
    res = _commands(0.0, e, np.zeros((4, 2)), V, GAMMA)
    np.testing.assert_array_equal(_stack(res, "inside_envelope"), [True, False, False, False])
    assert np.all(np.isfinite(_stack(res, "p_dot_des")))
    assert np.all(np.abs(_stack(res, "eps")) <= np.arctanh(1 - 1e-6) + 1e-9)


def test_scaled_inverse_reaches_the_slot_where_the_exact_law_stalls() -> None:
    # The same start as the stall test, with mu_inverse="scale" (f_ie^-1 I for mu^-1): the
    # along-track command is parallel to -e, so the point passes the fold.  After 6 s every
    # follower is within 1 cm of its slot (measured < 1e-4 m: exponential at rate >= k11 = 5 1/s
    # once the 10 m/s cap releases) and l never leaves its envelope.
    params = PositionLawParams(sig_mode="norm", max_relative_speed=10.0, mu_inverse="scale")
    lyap, l1, inside = _fly_kinematic(GEO, P0.copy(), D_IL, params, 6.0, 1e-3)
    assert inside.all()
    assert np.all(np.abs(l1[-1]) < 0.01)
    # |e| <= |S| / f_ie and f_ie >= 1
    assert np.all(np.sqrt(2 * lyap[-1]) < 0.01 * GEO.m_l)
