"""The Tacview export (testbed/replay/acmi.py) read back by an ACMI reader written apart from ours (pyacmi), on the
golden paper_diamond logs (10 s on the simplified plant, 5 s on JSBSim; no flight here).

Positions go back to the paper's frame through pymap3d's Vincenty *inverse* geodesic (``vdist``), another
algorithm than the rhumb-line *direct* solution the writer uses: between the same two points the rhumb line is
longer than the geodesic by a relative (d tan(lat) / R)^2 / 24, below 1e-9 m over this log's 400 m, so the
replay's 0.1 m tolerance is all for the writer's rounding (1e-9 deg, about 0.1 mm) and its mistakes.
Events: pyacmi does not keep them ("Unknown global property: Event"), so they are read by the few lines of
``events_of`` below, written from the reference's event syntax (``0,Event=Type|id|...|text`` after a ``#t``).
"""

from __future__ import annotations

import dataclasses
import gzip
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from pyacmi import Acmi
from pymap3d.vincenty import vdist

from testbed.cli.main import main
from testbed.files.log_csv import read_csv_log
from testbed.replay.acmi import ACMI_FILE, FOLLOWER_BASE, LEADER_ID, SLOT_BASE, acmi_text, write_acmi
from testbed.replay.meta import ReplayMeta
from testbed.scenario.geodesy import GeoOrigin
from testbed.scenario.loading import dump_scenario, load_scenario

ROOT = Path(__file__).resolve().parents[4]
GOLDEN = ROOT / "tests" / "integration" / "data" / "golden" / "paper_diamond_simplified_10s.csv.gz"
GOLDEN_JSBSIM = GOLDEN.with_name("paper_diamond_jsbsim_5s.csv.gz")
PAPER = ROOT / "scenarios" / "paper_diamond.yaml"
POSITION_TOL_M = 0.1  # the replay's promise (docs/replay.md)
ANGLE_TOL_DEG = 0.01  # the replay's promise (docs/replay.md)
ORIGINS = (GeoOrigin(), GeoOrigin(latitude_deg=47.4, longitude_deg=8.5, heading_deg=30.0))


@pytest.fixture(scope="module")
def golden(tmp_path_factory) -> pd.DataFrame:
    path = tmp_path_factory.mktemp("golden") / "log.csv"
    path.write_bytes(gzip.decompress(GOLDEN.read_bytes()))
    return read_csv_log(path)


@pytest.fixture(scope="module")
def meta() -> ReplayMeta:
    return ReplayMeta.from_scenario(load_scenario(PAPER), str(PAPER))


def read_back(text: str, tmp_path: Path) -> Acmi:
    path = tmp_path / "replay.txt.acmi"
    path.write_text(text, encoding="utf-8")
    acmi = Acmi()
    acmi.load_acmi(str(path))
    return acmi


def events_of(text: str) -> list[tuple[float, str, list[str], str]]:
    """(frame time, event type, object ids, text) of every event, by the reference's syntax."""
    out, t = [], None
    for line in text.lstrip("\ufeff").splitlines():
        if line.startswith("#"):
            t = float(line[1:])
        elif line.startswith("0,Event="):
            parts = line[len("0,Event=") :].split("|")
            out.append((t, parts[0], parts[1:-1], parts[-1]))
    return out


def to_paper(obj, times, origin: GeoOrigin, altitude_m: float) -> tuple[np.ndarray, np.ndarray]:
    """An ACMI object's positions at ``times`` back in the paper's frame (module docstring)."""
    lat = np.array([obj.latitude(t) for t in times])
    lon = np.array([obj.longitude(t) for t in times])
    alt = np.array([obj.altitude(t) for t in times])
    n = len(times)
    dist, az = vdist(np.full(n, origin.latitude_deg), np.full(n, origin.longitude_deg), lat, lon)
    x = np.asarray(dist) * np.sign(np.cos(np.radians(np.asarray(az) - origin.heading_deg)))
    return x, alt - altitude_m


@pytest.fixture(scope="module")
def golden_jsbsim(tmp_path_factory) -> pd.DataFrame:
    path = tmp_path_factory.mktemp("golden_jsbsim") / "log.csv"
    path.write_bytes(gzip.decompress(GOLDEN_JSBSIM.read_bytes()))
    return read_csv_log(path)


@pytest.mark.parametrize(
    ("plant", "origin"),
    [("simplified", ORIGINS[0]), ("simplified", ORIGINS[1]), ("jsbsim", ORIGINS[1])],
    ids=("simplified-default", "simplified-zurich_30deg", "jsbsim-zurich_30deg"),
)
def test_followers_round_trip_to_the_log(request, meta, plant, origin, tmp_path):
    golden = request.getfixturevalue("golden" if plant == "simplified" else "golden_jsbsim")
    meta = dataclasses.replace(meta, origin=origin)
    acmi = read_back(acmi_text(golden, meta), tmp_path)
    ticks = np.sort(golden["t"].unique())
    assert acmi.file_type == "text/acmi/tacview" and acmi.file_version == 2.2
    assert (acmi.reference_latitude, acmi.reference_longitude) == (origin.latitude_deg, origin.longitude_deg)
    assert acmi.reference_time.isoformat() + "Z" == origin.time_utc.replace("Z", "")[:19] + "Z"
    # one frame per logged tick, at its time (10 s and 5 s at 50 Hz)
    assert len(acmi.timeframes) == len(ticks) == (501 if plant == "simplified" else 251)
    np.testing.assert_allclose(acmi.timeframes, ticks, rtol=0, atol=1e-6)
    worst_x = worst_z = worst_angle = 0.0
    for u, part in golden.groupby("uav"):
        part = part.sort_values("t")
        obj = acmi.objects[f"{FOLLOWER_BASE + int(u):X}"]
        assert obj.tags == "Air+FixedWing" and obj.name == f"uav{u}"
        assert obj.get_value("Group") == "paper_diamond" and obj.get_value("Color")
        x, z = to_paper(obj, ticks, origin, meta.origin_altitude_m)
        np.testing.assert_allclose(x, part["x"], rtol=0, atol=POSITION_TOL_M)
        np.testing.assert_allclose(z, part["z"], rtol=0, atol=POSITION_TOL_M)
        pitch = np.array([obj.pitch(t) for t in ticks])
        np.testing.assert_allclose(pitch, np.degrees(part["gamma"] + part["alpha"]), rtol=0, atol=ANGLE_TOL_DEG)
        assert all(obj.roll(t) == 0.0 for t in ticks)
        np.testing.assert_allclose([obj.yaw(t) for t in ticks], origin.heading_deg, rtol=0, atol=ANGLE_TOL_DEG)
        worst_x = max(worst_x, float(np.max(np.abs(x - part["x"]))))
        worst_z = max(worst_z, float(np.max(np.abs(z - part["z"]))))
        worst_angle = max(worst_angle, float(np.max(np.abs(pitch - np.degrees(part["gamma"] + part["alpha"])))))
    # far inside the tolerance: the rounding of the file's decimals (0.1 mm, 1e-3 m, 1e-6 deg)
    assert worst_x < 1e-3 and worst_z <= 5e-4 + 1e-9 and worst_angle <= 5e-7 + 1e-12, (worst_x, worst_z, worst_angle)


def test_leader_and_slots_are_markers_where_the_log_puts_them(golden, meta, tmp_path):
    origin = ORIGINS[1]
    meta = dataclasses.replace(meta, origin=origin)
    acmi = read_back(acmi_text(golden, meta), tmp_path)
    ticks = np.sort(golden["t"].unique())
    first = golden[golden["uav"] == 1].sort_values("t")
    leader = acmi.objects[f"{LEADER_ID:X}"]
    assert leader.name == "virtual leader" and leader.tags == "Navaid+Waypoint"
    x, z = to_paper(leader, ticks, origin, meta.origin_altitude_m)
    np.testing.assert_allclose(x, first["leader_x"], rtol=0, atol=POSITION_TOL_M)
    np.testing.assert_allclose(z, first["leader_z"], rtol=0, atol=POSITION_TOL_M)
    for _, part in golden.groupby("uav"):
        part = part.sort_values("t")
        slot = int(part["slot"].iloc[0])
        marker = acmi.objects[f"{SLOT_BASE + slot:X}"]
        assert marker.name == f"slot {slot}" and marker.tags == "Navaid+Waypoint"
        x, z = to_paper(marker, ticks, origin, meta.origin_altitude_m)
        # the slot the follower flies to: the true leader plus its offset, i.e. its position minus its error
        np.testing.assert_allclose(x, part["x"] - part["e_x"], rtol=0, atol=POSITION_TOL_M)
        np.testing.assert_allclose(z, part["z"] - part["e_z"], rtol=0, atol=POSITION_TOL_M)
    assert len(acmi.objects) == 1 + 4 + 4


def test_events_are_the_collisions_the_closest_approach_and_the_convergence(golden, meta):
    # paper_diamond's followers start 2.236 m apart and converge within 2 m of their slots inside 10 s:
    # a 2.5 m collision radius and a 2 m threshold give this log collisions and a convergence to report.
    meta = dataclasses.replace(meta, collision_radius_m=2.5, convergence_threshold_m=2.0)
    events = events_of(acmi_text(golden, meta))
    # the same quantities from the log, without the testbed's metrics
    wide = {c: golden.pivot(index="t", columns="uav", values=c) for c in ("x", "z", "e_x", "e_z")}
    ticks = wide["x"].index.to_numpy()
    expected = set()
    for i in range(1, 5):
        for j in range(i + 1, 5):
            close = np.hypot(wide["x"][i] - wide["x"][j], wide["z"][i] - wide["z"][j]).to_numpy() < 2.5
            starts = np.flatnonzero(close & ~np.concatenate([[False], close[:-1]]))
            expected |= {(float(ticks[k]), f"{FOLLOWER_BASE + i:X}", f"{FOLLOWER_BASE + j:X}") for k in starts}
    assert expected  # the test has something to find
    collisions = {(t, *ids) for t, kind, ids, text in events if text.startswith("collision")}
    assert collisions == expected
    assert all(kind == "Message" for _, kind, _, text in events if text.startswith("collision"))
    err_ok = (np.hypot(wide["e_x"], wide["e_z"]) <= 2.0).all(axis=1).to_numpy()
    last_bad = np.flatnonzero(~err_ok)[-1]
    converged = [(t, kind) for t, kind, _, text in events if text.startswith("formation converged")]
    assert converged == [(float(ticks[last_bad + 1]), "Bookmark")]
    closest = [(t, ids) for t, _, ids, text in events if text.startswith("closest approach")]
    d = {
        (i, j): np.hypot(wide["x"][i] - wide["x"][j], wide["z"][i] - wide["z"][j]).to_numpy()
        for i in range(1, 5)
        for j in range(i + 1, 5)
    }
    (i, j), k = min(((p, int(np.argmin(v))) for p, v in d.items()), key=lambda pk: d[pk[0]][pk[1]])
    assert closest == [(float(ticks[k]), [f"{FOLLOWER_BASE + i:X}", f"{FOLLOWER_BASE + j:X}"])]


def test_no_event_without_a_collision_or_a_convergence(golden, meta):
    # the paper's 1 m radius and 0.5 m threshold: no collision, and the 10 s log ends before convergence
    events = events_of(acmi_text(golden, meta))
    assert [text.split(":")[0] for _, _, _, text in events] == ["closest approach"]


def test_the_same_log_gives_the_same_bytes(golden, meta, tmp_path):
    text = acmi_text(golden, meta)
    path = write_acmi(golden, meta, tmp_path / "a.txt.acmi")
    assert path.read_bytes() == text.encode("utf-8") == acmi_text(golden.copy(), meta).encode("utf-8")
    assert path.read_bytes().startswith(b"\xef\xbb\xbfFileType=text/acmi/tacview\nFileVersion=2.2\n")
    shuffled = golden.sample(frac=1.0, random_state=1)  # row order is not part of the log's meaning
    assert acmi_text(shuffled, meta) == text


def test_text_properties_are_escaped(golden, meta, tmp_path):
    names = ("a,b", "line\nbreak", "pipe|d", "uav4")
    text = acmi_text(golden, dataclasses.replace(meta, names=names, title="t,x", collision_radius_m=2.5))
    assert "Name=a\\,b," in text and "Name=line break," in text and "Group=t\\,x" in text
    assert all(line.count("|") == 3 for line in text.splitlines() if line.startswith("0,Event=Message|1002|1003|"))
    acmi = read_back(text, tmp_path)  # and a reader still finds every object
    assert len(acmi.objects) == 9


# ------------------------------------------------------------------------------------------------------
# the command
# ------------------------------------------------------------------------------------------------------


def cli(capsys, *argv) -> tuple[int, str, str]:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = int(exc.code or 0)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def run_dir(golden, tmp_path) -> Path:
    """A run folder as formation run leaves it: the log and its resolved scenario (at another origin)."""
    golden.to_csv(tmp_path / "log.csv", index=False)
    scenario = dataclasses.replace(load_scenario(PAPER), origin=ORIGINS[1])
    dump_scenario(scenario, tmp_path / "scenario.resolved.yaml")
    return tmp_path


def test_export_takes_the_origin_from_beside_the_log(capsys, golden, meta, run_dir):
    code, out, err = cli(capsys, "export", run_dir / "log.csv", "--format", "acmi")
    assert code == 0, err
    assert "501 frames, 4 followers" in out and "scenario.resolved.yaml" in out
    expected = acmi_text(golden, dataclasses.replace(meta, origin=ORIGINS[1]))
    assert (run_dir / ACMI_FILE).read_text(encoding="utf-8") == expected
    # --scenario names another: the paper's own, at the default origin
    code, out, err = cli(capsys, "export", run_dir / "log.csv", "--scenario", PAPER, "--out", run_dir / "b.acmi")
    assert code == 0, err
    assert (run_dir / "b.acmi").read_text(encoding="utf-8") == acmi_text(golden, meta)
    # no scenario beside the log: the documented defaults
    (run_dir / "scenario.resolved.yaml").unlink()
    code, out, err = cli(capsys, "export", run_dir / "log.csv", "--out", run_dir / "c.acmi")
    assert code == 0 and "scenario: defaults" in out
    assert (run_dir / "c.acmi").read_text(encoding="utf-8") == acmi_text(golden, ReplayMeta())


def test_export_refuses_bad_input_in_one_line(capsys, golden, run_dir):
    golden[["t", "uav", "x", "z"]].to_csv(run_dir / "thin.csv", index=False)
    golden.iloc[:0].to_csv(run_dir / "header.csv", index=False)
    six = ROOT / "scenarios" / "v_six.yaml"
    late = golden["t"] >= 5.0
    mutations = {  # each once taken (a uav of 0, 1.5 or NaN; positions the geodesy was fed 2000 km or 200 km away)
        "uav0": golden.assign(uav=golden["uav"].where(golden["uav"] != 2, 0)),
        "uav_half": golden.assign(uav=golden["uav"].where(golden["uav"] != 2, 1.5)),
        "uav_nan": golden.assign(uav=golden["uav"].where(golden["uav"] != 3, np.nan)),
        "far": golden.assign(x=golden["x"].where(~late, 2e6)),
        "leader_far": golden.assign(leader_x=golden["leader_x"].where(~late, -2e6)),
        "high": golden.assign(z=golden["z"].where(~late, 2e5)),
    }
    for name, log in mutations.items():
        log.to_csv(run_dir / f"{name}.csv", index=False)
    polar = dataclasses.replace(load_scenario(PAPER), origin=GeoOrigin(latitude_deg=89.899, heading_deg=0.0))
    dump_scenario(polar, run_dir / "polar.yaml")  # 0.001 deg (112 m) from the margin: the followers fly past it
    for argv, code, words in (
        (("export", run_dir / "uav0.csv"), 2, "uav0.csv': column uav = 0 (data row 2): must be a follower number"),
        (("export", run_dir / "uav_half.csv"), 2, "column uav = 1.5 (data row 2): must be a follower number"),
        (("export", run_dir / "uav_nan.csv"), 2, "column uav = nan (data row 3): must be a follower number"),
        (("export", run_dir / "far.csv"), 2, "far.csv': x = 2e+06 m (t = 5 s, uav 1): is beyond 1000 km of the"),
        (("export", run_dir / "leader_far.csv"), 2, "leader_x = -2e+06 m (t = 5 s): is beyond 1000 km"),
        (("export", run_dir / "high.csv"), 2, "z = 200000 m (t = 5 s, uav 1): puts it at 200300 m above sea level"),
        (
            ("export", run_dir / "log.csv", "--scenario", run_dir / "polar.yaml"),
            2,
            "from origin.latitude_deg = 89.899 at origin.heading_deg = 0 it would cross the north pole or come within",
        ),
        (("export", run_dir / "missing.csv"), 2, "missing.csv: cannot read the log: No such file"),
        (("export", run_dir / "thin.csv"), 2, "missing columns slot, V, gamma, alpha, leader_x"),
        (("export", run_dir / "header.csv"), 2, "header.csv': has no rows, only a header"),
        (("export", run_dir / "log.csv", "--format", "kml"), 2, "invalid choice: 'kml'"),
        (("export", run_dir / "log.csv", "--scenario", six), 2, "has 4 followers (1 .. 4), but the scenario"),
        (("export", run_dir / "log.csv", "--out", run_dir / "no" / "x.acmi"), 2, "does not exist"),
        (("export", run_dir / "log.csv", "--out", "/sys/formation-test.acmi"), 3, "/sys"),
    ):
        got, _, err = cli(capsys, *argv)
        assert got == code, (argv, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        assert words in err, err
        assert not (run_dir / ACMI_FILE).exists() and not list(run_dir.glob(".*.tmp-*")), argv  # nothing half-written
