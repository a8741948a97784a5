"""The scenario origin (testbed/scenario/geodesy.py): its checks, its defaults, and the conversion's frame conventions
against closed forms on the sphere-free cases (the ACMI tests read whole flights back)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from controller.errors import ConfigError
from testbed.scenario.geodesy import (
    ALTITUDE_RANGE_M,
    MAX_RANGE_M,
    POLE_MARGIN_DEG,
    GeoOrigin,
    paper_to_geodetic,
    track_problem,
)
from testbed.scenario.loading import dump_scenario, load_scenario

ROOT = Path(__file__).resolve().parents[4]
PAPER = ROOT / "scenarios" / "paper_diamond.yaml"


@pytest.mark.parametrize(
    ("origin", "words"),
    [
        ({"latitude_deg": 90.0}, "origin.latitude_deg = 90.0: must be in [-89.9, 89.9] deg"),
        ({"latitude_deg": -89.95}, "origin.latitude_deg = -89.95: must be in [-89.9, 89.9] deg"),
        ({"longitude_deg": -180.5}, "origin.longitude_deg = -180.5: must be in [-180, 180] deg"),
        ({"heading_deg": 360.0}, "origin.heading_deg = 360.0: must be in [0, 360) deg"),
        ({"time_utc": "2000-01-01 12:00:00"}, "origin.time_utc = '2000-01-01 12:00:00': must be a UTC time"),
        ({"time_utc": "2001-02-29T00:00:00Z"}, "(a date and time that exist)"),
        ({"time_utc": 2000}, "origin.time_utc = 2000: must be a string"),
        ({"lat": 1.0}, "origin.lat = 1.0: unknown field of GeoOrigin; allowed: latitude_deg"),
    ],
)
def test_a_bad_origin_is_refused_in_one_line(origin, words):
    data = yaml.safe_load(PAPER.read_text())
    with pytest.raises(ConfigError) as exc:
        load_scenario({**data, "origin": origin}, source="s.yaml")
    assert str(exc.value).startswith("s.yaml: ") and words in str(exc.value) and "\n" not in str(exc.value)


def test_the_origin_defaults_and_is_written_to_the_resolved_scenario(tmp_path):
    s = load_scenario(PAPER)
    assert s.origin == GeoOrigin(0.0, 0.0, 0.0, "2000-01-01T12:00:00Z")
    moved = dataclasses.replace(s, origin=GeoOrigin(47.4, 8.5, 30.0, "2024-06-21T10:30:00.5Z"))
    text = dump_scenario(moved, tmp_path / "r.yaml")
    assert "time_utc: '2024-06-21T10:30:00.5Z'" in text  # quoted, so YAML reads it back as text
    assert load_scenario(tmp_path / "r.yaml").origin == moved.origin


def test_x_runs_along_the_heading_and_z_is_height_above_the_origin():
    # On a meridian (heading 0 or 180) the rhumb line is the meridian: the latitude moves by x / M, M the WGS84
    # meridian radius of curvature, and the longitude stays.  M at the equator = a (1 - e^2).
    a, f = 6378137.0, 1 / 298.257223563
    m_equator = a * (1 - f * (2 - f))
    x = np.array([-20.0, 0.0, 100.0])
    lat, lon, alt = paper_to_geodetic(x, np.array([1.0, -2.0, 3.0]), GeoOrigin(), 300.0)
    np.testing.assert_allclose(np.radians(lat) * m_equator, x, rtol=0, atol=1e-6)  # M varies by 1e-11 over 100 m
    np.testing.assert_allclose(lon, 0.0, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(alt, [301.0, 298.0, 303.0])
    # due east on the equator: along the equator, of radius a
    lat, lon, _ = paper_to_geodetic(x, np.zeros(3), GeoOrigin(heading_deg=90.0), 0.0)
    np.testing.assert_allclose(np.radians(lon) * a, x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(lat, 0.0, rtol=0, atol=1e-12)
    # a missing position stays missing
    lat, lon, alt = paper_to_geodetic(np.array([np.nan, 1.0]), np.array([0.0, np.inf]), GeoOrigin(), 0.0)
    assert np.isnan(lat).all() and np.isnan(lon).all() and np.isnan(alt).all()


def test_positions_beyond_the_earths_reach_are_found():
    o = GeoOrigin()
    x, z = np.array([0.0, MAX_RANGE_M, -MAX_RANGE_M]), np.zeros(3)
    assert track_problem(x, z, o, 300.0) is None  # the bound itself is placed
    assert track_problem(np.array([0.0, -MAX_RANGE_M - 1.0]), np.zeros(2), o, 300.0)[:2] == (1, "x")
    lo, hi = ALTITUDE_RANGE_M
    assert track_problem(np.zeros(2), np.array([lo - 300.0, hi - 300.0]), o, 300.0) is None
    k, axis, why = track_problem(np.zeros(3), np.array([0.0, 0.0, hi - 299.0]), o, 300.0)
    assert (k, axis) == (2, "z") and f"{hi + 1:g} m above sea level" in why
    assert track_problem(np.array([np.nan]), np.array([np.inf]), o, 300.0) is None  # no position: nothing placed


@pytest.mark.parametrize(("latitude", "heading"), [(89.0, 0.0), (89.0, 60.0), (-89.5, 180.0), (-89.5, 240.0)])
def test_a_track_that_would_near_a_pole_is_found_just_past_the_margin(latitude, heading):
    """The x at which the rhumb line reaches 90 - margin, found by bisection on pymap3d's direct solution (which
    the check does not use): just inside it is placed, within |latitude| <= 90 - margin (1e-9 deg), 1 m beyond
    it is refused; a heading away from the pole never is."""
    o = GeoOrigin(latitude_deg=latitude, heading_deg=heading)
    limit = 90.0 - POLE_MARGIN_DEG
    lo, hi = 0.0, MAX_RANGE_M
    for _ in range(80):
        mid = (lo + hi) / 2
        lat, _, _ = paper_to_geodetic(np.array([mid]), np.zeros(1), o, 0.0)
        lo, hi = (mid, hi) if abs(float(lat[0])) < limit else (lo, mid)
    assert track_problem(np.array([lo - 1.0]), np.zeros(1), o, 0.0) is None
    lat, _, _ = paper_to_geodetic(np.array([lo - 1.0]), np.zeros(1), o, 0.0)
    assert abs(float(lat[0])) <= limit + 1e-9
    k, axis, why = track_problem(np.array([0.0, lo + 1.0]), np.zeros(2), o, 0.0)
    assert (k, axis) == (1, "x") and ("north" if latitude > 0 else "south") in why
    assert track_problem(np.array([-(lo + 1.0)]), np.zeros(1), o, 0.0) is None  # behind the origin: away from it
    east = GeoOrigin(latitude_deg=latitude, heading_deg=90.0)  # a parallel: the latitude never changes
    assert track_problem(np.array([MAX_RANGE_M]), np.zeros(1), east, 0.0) is None
