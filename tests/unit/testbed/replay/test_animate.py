"""The animation (testbed/replay/animation.py) on the golden paper_diamond log (10 s, simplified plant; no flight here):
what its artists hold at a tick is the log's, and the files it writes have the frames it says."""

from __future__ import annotations

import dataclasses
import gzip
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from controller.errors import ConfigError
from testbed.cli.main import main
from testbed.files.log_csv import read_csv_log
from testbed.replay.animation import MAX_FRAMES, build_animation, frame_count, save_animation
from testbed.replay.meta import ReplayMeta

ROOT = Path(__file__).resolve().parents[4]
GOLDEN = ROOT / "tests" / "integration" / "data" / "golden" / "paper_diamond_simplified_10s.csv.gz"


@pytest.fixture(scope="module")
def golden(tmp_path_factory) -> pd.DataFrame:
    path = tmp_path_factory.mktemp("golden") / "log.csv"
    path.write_bytes(gzip.decompress(GOLDEN.read_bytes()))
    return read_csv_log(path)


def at(log: pd.DataFrame, t: float) -> pd.DataFrame:
    rows = log[np.isclose(log["t"], t, rtol=0, atol=1e-9)].sort_values("uav")
    assert len(rows) == 4
    return rows


@pytest.mark.parametrize("frame", ["leader", "inertial"])
def test_the_artists_hold_the_logged_positions(golden, frame):
    anim = build_animation(golden, ReplayMeta(), frame=frame, speed=5.0, fps=25)
    # 5 flight seconds per video second at 25 fps: frame k shows t = 0.2 k, so frame 35 is t = 7 s
    anim.update(35)
    rows = at(golden, 7.0)
    lx, lz = rows["leader_x"].to_numpy(), rows["leader_z"].to_numpy()
    x, z = rows["x"].to_numpy(), rows["z"].to_numpy()
    if frame == "leader":
        x, z, lx, lz = x - lx, z - lz, lx * 0, lz * 0
    np.testing.assert_allclose(anim.followers.get_offsets(), np.column_stack([x, z]), rtol=0, atol=1e-9)
    for j, line in enumerate(anim.trails):  # the trail ends where the follower is
        tx, tz = line.get_data()
        assert len(tx) == 351 and (tx[-1], tz[-1]) == pytest.approx((x[j], z[j]), abs=1e-9)
    assert anim.leader.get_data()[0][0] == pytest.approx(lx[0], abs=1e-9)
    slots = rows[["slot_x", "slot_z"]].to_numpy() + np.column_stack([lx, lz])
    np.testing.assert_allclose(anim.slots.get_offsets(), slots, rtol=0, atol=1e-9)
    assert anim.clock.get_text().startswith("t =   7.00 s")
    # every pair's segment, between the two positions drawn
    segments = anim.links.get_segments()
    assert len(segments) == 6
    ends = {tuple(np.round(p, 9)) for s in segments for p in s}
    assert ends == {tuple(np.round(p, 9)) for p in np.column_stack([x, z])}


def test_frames_show_the_latest_tick_at_their_time(golden):
    anim = build_animation(golden, ReplayMeta(), speed=10.0, fps=25)
    assert anim.n_frames == 26  # 10 s at 10x, 25 fps: 0, 0.4, ..., 10 s
    np.testing.assert_allclose(anim.ticks[anim.frame_ticks], np.arange(26) * 0.4, rtol=0, atol=1e-9)
    assert anim.tick_at(0.03) == 1 and anim.tick_at(-1.0) == 0 and anim.tick_at(99.0) == len(anim.ticks) - 1


def test_separations_are_coloured_against_the_collision_radius(golden):
    # at t = 0 followers 2 and 3 are 2.236 m apart, the closest pair (docs/reproduction.md)
    anim = build_animation(golden, dataclasses.replace(ReplayMeta(), collision_radius_m=2.5))
    anim.show(0)
    reds = [c for c in anim.links.get_colors() if c[0] > 0.8 and c[1] < 0.1]
    assert len(reds) == 1
    assert "worst separation so far 2.24 m (UAV 2-3, t = 0.00 s)" in anim.worst.get_text()
    assert anim.worst.get_color() != "0.15"  # red: below the radius
    anim.show(len(anim.ticks) - 1)
    assert "2.24 m (UAV 2-3, t = 0.00 s)" in anim.worst.get_text()  # the worst so far stays the worst
    calm = build_animation(golden, ReplayMeta())  # 1 m: no pair closer
    assert not [c for c in calm.links.get_colors() if c[0] > 0.8 and c[1] < 0.1]


def test_mp4_and_gif_have_the_frames_they_say(golden, tmp_path):
    import imageio_ffmpeg
    from PIL import Image

    anim = build_animation(golden, ReplayMeta(), speed=50.0, size_in=(4.8, 2.7))
    assert anim.n_frames == 6
    seen = []
    out, wall, note = save_animation(anim, tmp_path / "a.mp4", dpi=40, progress=lambda f, t: seen.append((f, t)))
    assert out == tmp_path / "a.mp4" and note == "" and wall > 0
    assert imageio_ffmpeg.count_frames_and_secs(str(out)) == (6, 6 / 25)  # ffmpeg's own count of the file
    reader = imageio_ffmpeg.read_frames(str(out))
    try:
        assert next(reader)["size"] == (192, 108)
    finally:
        reader.close()  # closes ffmpeg's pipes (consuming it to the end would leave them open)
    assert seen[-1] == (1.0, 10.0) and len(seen) == 6
    out, _, _ = save_animation(anim, tmp_path / "a.gif", dpi=40)
    with Image.open(out) as gif:
        assert gif.n_frames == 6 and gif.size == (192, 108)


def cli(capsys, *argv) -> tuple[int, str]:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = int(exc.code or 0)
    return code, capsys.readouterr().err


def test_animate_refuses_bad_input_in_one_line(capsys, golden, tmp_path):
    golden.to_csv(tmp_path / "log.csv", index=False)
    golden[["t", "uav", "x", "z"]].to_csv(tmp_path / "thin.csv", index=False)
    golden.iloc[:0].to_csv(tmp_path / "header.csv", index=False)
    last = golden[golden["t"] == golden["t"].max()].assign(t=1e9)  # a 1e9 s gap: once a 1.8 TiB frame index
    pd.concat([golden, last]).to_csv(tmp_path / "gap.csv", index=False)
    golden.assign(uav=golden["uav"] - 3).to_csv(tmp_path / "negative.csv", index=False)
    log = tmp_path / "log.csv"
    for argv, code, words in (
        (("animate", tmp_path / "missing.csv"), 2, "missing.csv: cannot read the log"),
        (("animate", tmp_path / "negative.csv"), 2, "negative.csv': column uav = -2 (data row 1): must be a follower"),
        (("animate", tmp_path / "gap.csv"), 2, "gap.csv': spans 1e+09 s of flight, which at --speed 10 would be"),
        (("animate", tmp_path / "gap.csv", "--speed", "100"), 2, "at most 1,000,000 are allowed: no --speed up to"),
        (("animate", tmp_path / "thin.csv"), 2, "missing columns leader_x, leader_z, slot_x"),
        (("animate", log, "--speed", "0"), 2, "speed = '0': must be in [0.1, 100]"),
        (("animate", log, "--speed", "fast"), 2, "speed = 'fast': must be a number"),
        (("animate", log, "--dpi", "0"), 2, "dpi = '0': must be in [10, 600]"),
        (("animate", tmp_path / "header.csv"), 2, "has no rows, only a header"),
        (("animate", log, "--frame", "body"), 2, "invalid choice: 'body'"),
        (("animate", log, "--out", tmp_path / "a.avi"), 2, "must end in .mp4 or .gif"),
        (("animate", log, "--still", "3", "--out", tmp_path / "a.mp4"), 2, "must end in .png"),
        (("animate", log, "--out", "/sys/formation-test.mp4"), 3, "/sys"),
    ):
        got, err = cli(capsys, *argv)
        assert got == code, (argv, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        assert words in err, err


def test_animate_writes_a_still(capsys, golden, tmp_path):
    golden.to_csv(tmp_path / "log.csv", index=False)
    code, err = cli(capsys, "animate", tmp_path / "log.csv", "--still", "4", "--dpi", "30")
    assert code == 0, err
    from PIL import Image

    with Image.open(tmp_path / "frame.png") as png:
        assert png.size == (288, 162)


def test_the_frame_count_is_bounded_from_the_span_and_the_speed(golden, capsys, tmp_path):
    # floor(25 span / speed) + 1 frames: at 10x a span of (MAX_FRAMES - 1) * 0.4 s is exactly MAX_FRAMES frames
    assert frame_count((MAX_FRAMES - 1) * 0.4, 10.0) == MAX_FRAMES
    with pytest.raises(ConfigError, match=r"log: spans 400000 s .* 1,000,001 video frames .* give --speed >= 10\.1"):
        frame_count(MAX_FRAMES * 0.4, 10.0)
    assert frame_count(MAX_FRAMES * 0.4, 10.1) <= MAX_FRAMES  # the speed the line asks for fits
    assert frame_count(3600.0, 0.1) <= MAX_FRAMES  # the longest flight a scenario allows, at the slowest speed
    # a still of a log whose film would be too long is one picture: no frames indexed, no refusal
    last = golden[golden["t"] == golden["t"].max()].assign(t=1e9)
    pd.concat([golden, last]).to_csv(tmp_path / "gap.csv", index=False)
    code, err = cli(capsys, "animate", tmp_path / "gap.csv", "--still", "3", "--dpi", "20")
    assert code == 0, err
    assert (tmp_path / "frame.png").stat().st_size > 0


def test_interrupts_during_the_render_wait_for_a_frame_boundary():
    """``deferred_interrupts``: a signal inside the block is raised only by ``check`` (between frames: matplotlib's
    Agg once turned an interrupt raised inside it into a ValueError traceback), else when the block ends, and then
    in place of an error the block raised (a pipe to an ffmpeg the same Ctrl-C stopped); the handlers are
    restored after."""
    import os
    import signal

    from testbed.replay.animation import deferred_interrupts

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt) as info:
        with deferred_interrupts() as check:
            os.kill(os.getpid(), signal.SIGTERM)
            reached = True  # not raised at once: the handler only noted it
            check()
    assert reached and info.value.signum == signal.SIGTERM  # the command line exits 128 + signum
    with pytest.raises(KeyboardInterrupt) as info:
        with deferred_interrupts():
            os.kill(os.getpid(), signal.SIGINT)
            raise BrokenPipeError("ffmpeg stopped by the same Ctrl-C")
    assert not hasattr(info.value, "signum")  # SIGINT: a plain KeyboardInterrupt, as Python's own
    with pytest.raises(KeyboardInterrupt):  # noted, not checked: raised when the block ends
        with deferred_interrupts():
            os.kill(os.getpid(), signal.SIGINT)
    with deferred_interrupts() as check:  # nothing noted: nothing raised
        check()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
