"""The 3-D formation generator (testbed.studies.formation_generator_3d): what it draws stays inside the issue's
ranges, and every draw loads, round-trips and plans without a risky turn finding."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from controller.errors import ConfigError
from testbed.plan.flight_plan import plan_flight
from testbed.scenario.loading import load_scenario, scenario_to_yaml
from testbed.scenario.three_d import wrap_angle
from testbed.studies.formation_generator_3d import (
    MAX_START_OFFSET_M,
    PATH_KINDS,
    SHAPES,
    generate_formation_3d,
    shape_slots,
    slot_spacing,
)

SEEDS = range(24)


@pytest.mark.parametrize("seed", SEEDS)
def test_a_draw_is_inside_the_issue_ranges_and_plans(seed):
    s = generate_formation_3d(seed)
    assert s.three_d and 3 <= s.n <= 16
    assert load_scenario(yaml.safe_load(scenario_to_yaml(s))) == s
    path = s.leader.path
    assert 22.0 <= path.speed_mps <= 35.0
    radii = [g.radius_m for g in path.segments if g.radius_m is not None]
    assert radii and all(150.0 <= r <= 600.0 for r in radii)
    assert all(abs(g.climb_rate_mps) <= 2.0 for g in path.segments)
    plan = plan_flight(s, s.name)
    t = np.linspace(0.0, s.duration_s, 2001)
    assert float(np.max(np.abs(plan.three_d.path.bank(t)))) <= math.radians(35.0)
    assert not [f.line() for f in plan.findings if f.code.startswith("turn") and f.level == "risky"]
    starts, slots = s.initial_positions_3d(), s.slot_offsets_3d()
    chi0 = path.initial_course_rad
    c, sn = math.cos(chi0), math.sin(chi0)
    inertial_slots = np.column_stack(
        [c * slots[:, 0] - sn * slots[:, 1], sn * slots[:, 0] + c * slots[:, 1], slots[:, 2]]
    )
    assert np.all(np.linalg.norm(starts - inertial_slots, axis=1) <= MAX_START_OFFSET_M)
    assert np.all(np.abs(wrap_angle(np.array([f.course_rad for f in s.followers]) - chi0)) <= math.radians(20.0))
    assert float(np.min(plan.three_d.eps_bar_3d)) >= 2.0 * s.collision_radius_m


def test_every_kind_and_shape_is_drawn_and_each_plans_at_16():
    names = {generate_formation_3d(seed).name for seed in range(60)}
    for kind in PATH_KINDS:
        assert any(name.startswith(f"generated3d_{kind}_") for name in names), kind
    for shape in SHAPES:
        assert any(f"_{shape}_n" in name for name in names), shape
    for kind in PATH_KINDS:
        for shape in SHAPES:
            assert generate_formation_3d(5, kind=kind, shape=shape, n=16).n == 16


@pytest.mark.parametrize("shape", SHAPES)
def test_slots_are_at_least_one_spacing_apart(shape):
    s = slot_spacing()
    assert s >= 5.0  # 5 collision radii of 1 m, and the Aerosonde's 2.9 m span plus 2 m
    for n in (3, 7, 16):
        pts = shape_slots(shape, n, s)
        d = np.linalg.norm(pts[:, None] - pts[None], axis=-1) + np.diag(np.full(n, np.inf))
        assert d.min() >= s - 1e-9 and np.all(pts[:, 0] <= -s + 1e-9)


def test_one_line_refusals():
    for kwargs, word in (({"kind": "loop"}, "kind"), ({"shape": "wedge"}, "shape"), ({"n": 2}, "n = 2")):
        with pytest.raises(ConfigError, match=word) as info:
            generate_formation_3d(0, **kwargs)
        assert "\n" not in str(info.value)
