"""The scenario origin (testbed/scenario/geodesy.py): its checks, its defaults, and the conversion's frame conventions
against closed forms on the sphere-free cases (the ACMI tests read whole flights back)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from controller.errors import ConfigError
from testbed.scenario.geodesy import GeoOrigin, paper_to_geodetic
from testbed.scenario.loading import dump_scenario, load_scenario

ROOT = Path(__file__).resolve().parents[4]
PAPER = ROOT / "scenarios" / "paper_diamond.yaml"


@pytest.mark.parametrize(
    ("origin", "words"),
    [
        ({"latitude_deg": 90.0}, "origin.latitude_deg = 90.0: must be in (-90, 90) deg"),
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
