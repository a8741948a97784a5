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

**A 3-D log** (``y`` to the left of x, docs/three-d.md) is placed by :func:`paper3d_to_geodetic`: from the point x
along the rhumb line, y is the distance along the geodesic that leaves it at right angles, at true heading
``heading_deg - 90`` (to the left of x, y > 0) or ``heading_deg + 90`` (y < 0): pymap3d's Vincenty direct problem
(``pymap3d.vincenty.vreckon``).  The altitude stays ``origin_altitude_m`` + z, so a level formation stays level,
and y = 0 is the 2-D conversion exactly.  The frame is flat only to first order: the x axis at a lateral offset y
heads psi_0 plus the meridians' convergence, about y tan(latitude) / R (2e-3 deg at 250 m and 45 deg), which a
replay's yaw does not correct.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from datetime import datetime

import numpy as np

__all__ = [
    "GeoOrigin",
    "TIME_UTC_FORMAT",
    "MAX_RANGE_M",
    "ALTITUDE_RANGE_M",
    "POLE_MARGIN_DEG",
    "origin_problems",
    "track_problem",
    "paper_to_geodetic",
    "track_problem_3d",
    "paper3d_to_geodetic",
]

TIME_UTC_FORMAT = re.compile(r"^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}(\.\d{1,6})?Z$")
"""ISO 8601 UTC with a ``Z``, as Tacview's ReferenceTime (``2000-01-01T12:00:00Z``)."""

MAX_RANGE_M = 1_000_000.0
"""Largest |x| placed on the Earth [m]: 1000 km along the rhumb line, nine hours at 30 m/s and more than any flight
a scenario allows (3,600 s); beyond it a log is not one of ours."""
ALTITUDE_RANGE_M = (-1_000.0, 100_000.0)
"""Altitudes placed on the Earth [m above sea level]: from below the lowest land (the Dead Sea shore, -430 m) to the
Karman line."""
POLE_MARGIN_DEG = 0.1
"""The rhumb line must stay this far from either pole [deg of latitude, about 11 km]: it spirals into the pole,
where it has no heading, and its longitude turns ever faster as it nears it."""


@dataclass(frozen=True)
class GeoOrigin:
    """The scenario origin on the Earth (the scenario's ``origin`` block, ``docs/scenarios.md``).

    The defaults put the flight where the JSBSim plant flies it: on the equator at longitude 0, the x axis
    due north (``fdm_bridge/jsbsim_plant.py``), at noon UTC, which is local noon there.

    Attributes:
        latitude_deg: geodetic latitude of x = z = 0 [deg, WGS84], in [-89.9, 89.9] (:data:`POLE_MARGIN_DEG`
            from either pole: the pole has no heading).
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
    limit = 90.0 - POLE_MARGIN_DEG
    if not -limit <= origin.latitude_deg <= limit:
        out.append(
            (
                "latitude_deg",
                origin.latitude_deg,
                f"must be in [-{limit:g}, {limit:g}] deg (the poles have no heading; the rhumb line keeps "
                f"{POLE_MARGIN_DEG:g} deg from them)",
            )
        )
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


def track_problem(
    x: np.ndarray, z: np.ndarray, origin: GeoOrigin, origin_altitude_m: float
) -> tuple[int, str, str] | None:
    """The first position of ``x``, ``z`` (paper frame [m], one shape; non-finite ones skipped) that
    :func:`paper_to_geodetic` must not place, as (its flat index, ``"x"`` or ``"z"``, what is wrong), else None:
    |x| beyond :data:`MAX_RANGE_M`, an altitude ``origin_altitude_m`` + z outside :data:`ALTITUDE_RANGE_M`, or a
    rhumb line from the origin to x that crosses a pole or comes within :data:`POLE_MARGIN_DEG` of one (the
    meridian distance it covers is x cos(heading), pymap3d's ``meridian_dist``).  A track of |x| up to
    :data:`MAX_RANGE_M` that keeps the margin keeps |latitude| <= 90 - :data:`POLE_MARGIN_DEG`."""
    from pymap3d.lox import meridian_dist

    x = np.asarray(x, dtype=float).ravel()
    z = np.asarray(z, dtype=float).ravel()
    fx, fz = np.isfinite(x), np.isfinite(z)
    far = np.flatnonzero(fx & (np.abs(np.where(fx, x, 0.0)) > MAX_RANGE_M))
    if far.size:
        return int(far[0]), "x", f"is beyond {MAX_RANGE_M / 1000:g} km of the origin along the track"
    alt = origin_altitude_m + np.where(fz, z, 0.0)
    lo, hi = ALTITUDE_RANGE_M
    bad = np.flatnonzero(fz & ((alt < lo) | (alt > hi)))
    if bad.size:
        k = int(bad[0])
        return (
            k,
            "z",
            (
                f"puts it at {alt[k]:g} m above sea level (origin_altitude_m = {origin_altitude_m:g} + z); "
                f"the replay places altitudes in [{lo:g}, {hi:g}] m"
            ),
        )
    if not fx.any():
        return None
    north = math.cos(math.radians(origin.heading_deg))  # meridian distance per metre along the track
    limit = 90.0 - POLE_MARGIN_DEG
    m_limit = float(meridian_dist(limit))
    start = math.copysign(float(meridian_dist(abs(origin.latitude_deg))), origin.latitude_deg)  # pymap3d's is |.|
    reach = start + np.where(fx, x, 0.0) * north  # signed meridian distance from the equator [m]
    over = np.flatnonzero(fx & (np.abs(reach) > m_limit))
    if over.size:
        k = int(over[0])
        pole = "north" if reach[k] > 0 else "south"
        return (
            k,
            "x",
            (
                f"along the rhumb line from origin.latitude_deg = {origin.latitude_deg:g} at origin.heading_deg = "
                f"{origin.heading_deg:g} it would cross the {pole} pole or come within {POLE_MARGIN_DEG:g} deg of it; "
                f"the replay places positions at latitudes in [-{limit:g}, {limit:g}] deg"
            ),
        )
    return None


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


def track_problem_3d(
    x: np.ndarray, y: np.ndarray, z: np.ndarray, origin: GeoOrigin, origin_altitude_m: float
) -> tuple[int, str, str] | None:
    """:func:`track_problem` for a 3-D log: the first position (paper frame [m], x, y, z of one shape, non-finite
    ones skipped) that :func:`paper3d_to_geodetic` must not place, as (flat index, ``"x"``, ``"y"`` or ``"z"``,
    what is wrong), else None.  Besides :func:`track_problem`'s checks of x and z: |y| beyond :data:`MAX_RANGE_M`,
    and a lateral offset that ends within :data:`POLE_MARGIN_DEG` of a pole."""
    found = track_problem(x, z, origin, origin_altitude_m)
    if found is not None:
        return found
    y = np.asarray(y, dtype=float).ravel()
    fy = np.isfinite(y)
    far = np.flatnonzero(fy & (np.abs(np.where(fy, y, 0.0)) > MAX_RANGE_M))
    if far.size:
        return int(far[0]), "y", f"is beyond {MAX_RANGE_M / 1000:g} km of the rhumb line of x"
    lat, _, _ = paper3d_to_geodetic(np.ravel(x), y, np.ravel(z), origin, origin_altitude_m)
    limit = 90.0 - POLE_MARGIN_DEG
    with np.errstate(invalid="ignore"):
        over = np.flatnonzero(np.abs(lat.ravel()) > limit)
    if over.size:
        k = int(over[0])
        return (
            k,
            "y",
            f"puts it at latitude {lat.ravel()[k]:.4f} deg; the replay places positions at latitudes in "
            f"[-{limit:g}, {limit:g}] deg",
        )
    return None


def paper3d_to_geodetic(
    x: np.ndarray, y: np.ndarray, z: np.ndarray, origin: GeoOrigin, origin_altitude_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """3-D positions on the Earth (module docstring): x along the rhumb line as :func:`paper_to_geodetic`, then y
    [m] along the geodesic at right angles to it, to the left of x for y > 0 (true heading ``heading_deg - 90``).

    Args:
        x, y, z: positions [m] in the 3-D frame of docs/three-d.md (x forward, y left, z up), one shape.
        origin: where x = y = z = 0 is and where x points.
        origin_altitude_m: altitude of z = 0 [m above sea level].

    Returns:
        (latitude_deg, longitude_deg, altitude_m), each of the shape of x; y = 0 gives :func:`paper_to_geodetic`'s
        numbers bit for bit; the longitude is kept within 180 deg of the rhumb line's (no jump at the
        antimeridian from the offset).  Non-finite x, y or z give NaN.
    """
    from pymap3d.vincenty import vreckon

    x = np.asarray(x, dtype=float)
    y = np.broadcast_to(np.asarray(y, dtype=float), x.shape)
    lat0, lon0, alt = paper_to_geodetic(x, z, origin, origin_altitude_m)
    finite = np.isfinite(lat0) & np.isfinite(y)
    ys = np.where(finite, y, 0.0)
    off = finite & (ys != 0.0)
    lat, lon = lat0.copy(), lon0.copy()
    if off.any():
        azimuth = np.where(ys[off] > 0.0, origin.heading_deg - 90.0, origin.heading_deg + 90.0) % 360.0
        lat_o, lon_o = vreckon(lat0[off], lon0[off], np.abs(ys[off]), azimuth)
        lat[off] = lat_o
        lon[off] = lon0[off] + ((np.asarray(lon_o) - lon0[off] + 180.0) % 360.0 - 180.0)
    nan = ~finite
    lat[nan], lon[nan] = np.nan, np.nan
    return lat, lon, np.where(finite, alt, np.nan)
