"""Where the paper's frame lies on the Earth: the scenario origin and the conversion to latitude and longitude.

The paper's frame is flat (x forward, z up).  A replay on a globe (Tacview, ``docs/replay.md``) places it so:

* the origin, x = z = 0, is at ``latitude_deg``, ``longitude_deg`` (WGS84) and ``origin_altitude_m`` above
  sea level;
* x is the distance flown along the rhumb line (constant true heading, a loxodrome) that leaves the origin at
  ``heading_deg`` (clockwise from true north); negative x lies behind the origin on the same line;
* z is the height above the origin: altitude = ``origin_altitude_m`` + z, metres above sea level.

Why a rhumb line and not the tangent plane: the longitudinal testbed has no lateral motion, so its aircraft
hold one heading, and a constant heading is a rhumb line; the yaw of every object is then ``heading_deg``
everywhere, as the paper's frame says.  A tangent plane (ENU) would let the level formation climb away from the
Earth by x^2 / (2 R), 0.25 m over the 1.8 km of ``paper_diamond`` and 900 m over an hour's flight.  The JSBSim
plant flies the same way: north along the meridian of longitude 0 from the equator, x the arc flown and z the
altitude above the origin (``fdm_bridge/jsbsim_plant.py``); a meridian is a rhumb line.

The conversion itself is pymap3d's (``pymap3d.lox.loxodrome_direct``), not written here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from datetime import datetime

import numpy as np

__all__ = ["GeoOrigin", "TIME_UTC_FORMAT", "origin_problems", "paper_to_geodetic"]

TIME_UTC_FORMAT = re.compile(r"^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}(\.\d{1,6})?Z$")
"""ISO 8601 UTC with a ``Z``, as Tacview's ReferenceTime (``2000-01-01T12:00:00Z``)."""


@dataclass(frozen=True)
class GeoOrigin:
    """The scenario origin on the Earth (the scenario's ``origin`` block, ``docs/scenarios.md``).

    The defaults put the flight where the JSBSim plant flies it: on the equator at longitude 0, the x axis
    due north (``fdm_bridge/jsbsim_plant.py``), at noon UTC, which is local noon there.

    Attributes:
        latitude_deg: geodetic latitude of x = z = 0 [deg, WGS84], in (-90, 90): the pole has no heading.
        longitude_deg: its longitude [deg], in [-180, 180].
        heading_deg: true heading of the x axis [deg, clockwise from north], in [0, 360).
        time_utc: the UTC time of t = 0, ``YYYY-MM-DDThh:mm:ss[.ffffff]Z`` (quote it in YAML, which would
            otherwise read it as a date); Tacview lights the scene by it.
    """

    latitude_deg: float = 0.0
    longitude_deg: float = 0.0
    heading_deg: float = 0.0
    time_utc: str = "2000-01-01T12:00:00Z"


def origin_problems(origin: GeoOrigin) -> list[tuple[str, object, str]]:
    """What is wrong with ``origin``: (field, value, what is allowed) for each bad field, [] if none."""
    out: list[tuple[str, object, str]] = []
    if not -90.0 < origin.latitude_deg < 90.0:
        out.append(("latitude_deg", origin.latitude_deg, "must be in (-90, 90) deg (the poles have no heading)"))
    if not -180.0 <= origin.longitude_deg <= 180.0:
        out.append(("longitude_deg", origin.longitude_deg, "must be in [-180, 180] deg"))
    if not 0.0 <= origin.heading_deg < 360.0:
        out.append(("heading_deg", origin.heading_deg, "must be in [0, 360) deg, clockwise from true north"))
    allowed = "must be a UTC time YYYY-MM-DDThh:mm:ss[.ffffff]Z, e.g. '2000-01-01T12:00:00Z' (quoted in YAML)"
    if not TIME_UTC_FORMAT.match(origin.time_utc):
        out.append(("time_utc", origin.time_utc, allowed))
    else:
        try:
            datetime.strptime(origin.time_utc.split(".")[0].rstrip("Z"), "%Y-%m-%dT%H:%M:%S")
        except ValueError:
            out.append(("time_utc", origin.time_utc, allowed + " (a date and time that exist)"))
    return out


def paper_to_geodetic(
    x: np.ndarray, z: np.ndarray, origin: GeoOrigin, origin_altitude_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Paper-frame positions on the Earth (module docstring).

    Args:
        x, z: positions [m] in the paper's frame, any one shape.
        origin: where x = z = 0 is and where x points.
        origin_altitude_m: altitude of z = 0 [m above sea level].

    Returns:
        (latitude_deg, longitude_deg, altitude_m), each of the shape of x: WGS84 degrees and metres above sea
        level.  Non-finite x or z give NaN.
    """
    from pymap3d.lox import loxodrome_direct

    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    finite = np.isfinite(x) & np.isfinite(z)
    xs = np.where(finite, x, 0.0)
    # pymap3d takes a range >= 0: a point behind the origin lies on the same line, heading reversed.
    azimuth = np.where(xs >= 0.0, origin.heading_deg, (origin.heading_deg + 180.0) % 360.0)
    lat, lon = loxodrome_direct(origin.latitude_deg, origin.longitude_deg, np.abs(xs).ravel(), azimuth.ravel())
    lat = np.where(finite, np.reshape(lat, x.shape), np.nan)
    lon = np.where(finite, np.reshape(lon, x.shape), np.nan)
    return lat, lon, np.where(finite, origin_altitude_m + z, np.nan)
