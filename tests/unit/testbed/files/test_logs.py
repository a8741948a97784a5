"""testbed.files.log_csv: the log.csv written by polars' CSV writer (docs/log-format.md).

Fast, no JSBSim: blocks of made-up rows through CsvLogWriter and back through read_csv_log, with
the writer on the caller's thread and on its background thread.
"""

from __future__ import annotations

import csv
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import polars
import pytest

from testbed.files import log_csv as logs

NCOL = len(logs.COLUMNS)
INT_IDX = [logs.COLUMNS.index(c) for c in logs.INTEGER_COLUMNS]
FLOAT_IDX = [j for j in range(NCOL) if j not in INT_IDX]
HEADER = ",".join(logs.COLUMNS)
FIXTURE = Path(__file__).parents[1] / "data" / "log_v12g.csv"  # 8 rows of a paper run, written with "%.12g"

both_modes = pytest.mark.parametrize("background", [False, True], ids=["caller", "background"])


def random_block(seed: int, rows: int = 300) -> np.ndarray:
    """Doubles of every kind: random bit patterns (all magnitudes, 17 significant digits), the
    subnormal range, the largest and smallest doubles, -0.0; the integer columns 1 .. 4."""
    rng = np.random.default_rng(seed)
    bits = rng.integers(0, 2**64, size=(rows, NCOL), dtype=np.uint64)
    block = bits.view(np.float64).copy()
    block[~np.isfinite(block)] = 1.5
    sub = rng.integers(1, 2**52, size=rows // 3, dtype=np.uint64).view(np.float64)  # subnormals
    block[: sub.size, 3] = sub
    specials = [
        -0.0,
        0.0,
        5e-324,
        -5e-324,
        2.2250738585072014e-308,
        2.225073858507201e-308,
        1.7976931348623157e308,
        -1.7976931348623157e308,
        0.1,
        1 / 3,
        2.0**53 + 2,
        1e23,
        9.007199254740993e15,
    ]
    for k, v in enumerate(specials[:rows]):
        block[k, 4:] = v  # whole rows of the special value; the columns keep random values elsewhere
    block[:, INT_IDX[0]] = np.arange(rows) % 4 + 1
    block[:, INT_IDX[1]] = (np.arange(rows) + 2) % 4 + 1
    return block


def write(path: Path, blocks, background: bool, flush_every: int = 50, append: bool = False) -> bytes:
    with logs.CsvLogWriter(path, flush_every=flush_every, background=background) as writer:
        for b in blocks:
            (writer.append if append else writer.write_block)(b)
    return path.read_bytes()


def cells(text: bytes) -> list[list[str]]:
    return [line.split(",") for line in text.decode("ascii").splitlines()]


@both_modes
def test_random_doubles_round_trip_bit_for_bit(tmp_path, background):
    block = random_block(0)
    write(tmp_path / "log.csv", [block[:100], block[100:]], background)
    back = logs.read_csv_log(tmp_path / "log.csv")
    assert list(back.columns) == list(logs.COLUMNS) and len(back) == len(block)
    assert all(back[c].dtype == np.float64 for c in np.array(logs.COLUMNS)[FLOAT_IDX])
    got = back.to_numpy(dtype=float)
    np.testing.assert_array_equal(got.view(np.uint64), block.view(np.uint64))  # -0.0 and subnormals included
    assert np.signbit(back["z"].iloc[0]) and back["z"].iloc[0] == 0.0  # the -0.0 row


def test_header_unquoted_and_integer_columns_without_a_decimal_point(tmp_path):
    block = random_block(1, rows=8)
    block[:, 5] = 30.0  # an integral float in a float column: "30.0", read back as that double
    text = write(tmp_path / "log.csv", [block], background=False)
    lines = text.decode("ascii").split("\n")
    assert lines[0] == HEADER and '"' not in text.decode("ascii")
    assert lines[-1] == "" and len(lines) == 1 + 8 + 1
    rows = cells(text)[1:]
    for r, row in enumerate(rows):
        assert len(row) == NCOL
        assert [row[j] for j in INT_IDX] == [str(int(block[r, j])) for j in INT_IDX]  # "1", not "1.0"
        assert row[5] == "30.0"
    back = logs.read_csv_log(tmp_path / "log.csv")
    assert back["uav"].dtype == np.int64 and back["slot"].dtype == np.int64
    assert back["uav"].tolist() == block[:, INT_IDX[0]].astype(int).tolist()


def test_a_non_integral_value_in_an_integer_column_is_refused(tmp_path):
    block = random_block(2, rows=4)
    block[2, INT_IDX[1]] = 2.5
    with logs.CsvLogWriter(tmp_path / "log.csv", background=False) as writer:
        with pytest.raises(ValueError, match="slot"):
            writer.write_block(block)
        block[1, INT_IDX[0]] = np.nan
        block[2, INT_IDX[1]] = 2.0
        with pytest.raises(ValueError, match="uav"):
            writer.write_block(block)
    assert (tmp_path / "log.csv").read_text() == HEADER + "\n"


@both_modes
def test_nan_and_infinities_are_written_as_pandas_reads_them(tmp_path, background):
    block = random_block(3, rows=6)
    block[0, 3], block[1, 3], block[2, 3] = np.nan, np.inf, -np.inf
    block[3, 4] = -np.nan
    text = write(tmp_path / "log.csv", [block], background)
    rows = cells(text)[1:]
    assert [rows[0][3], rows[1][3], rows[2][3], rows[3][4]] == ["NaN", "inf", "-inf", "NaN"]
    back = logs.read_csv_log(tmp_path / "log.csv")
    x, z = back["x"].to_numpy(), back["z"].to_numpy()
    assert back["x"].dtype == np.float64 and math.isnan(x[0]) and x[1] == math.inf and x[2] == -math.inf
    assert math.isnan(z[3])
    finite = np.isfinite(block)
    np.testing.assert_array_equal(back.to_numpy(float)[finite].view(np.uint64), block[finite].view(np.uint64))


def test_a_log_kept_in_memory_is_the_frame_its_file_reads_as(tmp_path):
    """MemoryLog.frame() against read_csv_log of the file CsvLogWriter writes from the same blocks: the same
    columns, dtypes and doubles bit for bit (random bit patterns, subnormals, -0.0, NaN and the infinities),
    also with extra columns and an empty block between."""
    block = random_block(7)
    block[0, 3], block[1, 3], block[2, 3] = np.nan, np.inf, -np.inf
    extra = ("wind_x", "wind_z")
    columns = logs.COLUMNS + extra
    wide = np.hstack([block, random_block(8)[:, :2]])
    blocks = [wide[:120], wide[:0], wide[120:]]
    memory = logs.MemoryLog(columns)
    with logs.CsvLogWriter(tmp_path / "log.csv", columns=columns, background=False) as writer:
        for b in blocks:
            writer.write_block(b)
            memory.write_block(b)
    from_file, from_memory = logs.read_csv_log(tmp_path / "log.csv"), memory.frame()
    assert list(from_memory.columns) == list(from_file.columns)
    assert list(from_memory.dtypes) == list(from_file.dtypes)
    np.testing.assert_array_equal(
        from_memory.to_numpy(float).view(np.uint64), from_file.to_numpy(float).view(np.uint64)
    )
    assert len(logs.MemoryLog().frame()) == 0


def test_a_run_without_its_log_file_has_the_summary_of_the_run_with_it():
    """run_scenario(log_file=False) summarises the log it kept in memory: the summary of the same flight that
    wrote and read its log.csv, but for the wall time (the simplified plant, 5 s of paper_diamond)."""
    from testbed.flight.run import run_scenario

    paper = Path(__file__).parents[4] / "scenarios" / "paper_diamond.yaml"
    with_file = run_scenario(paper, plant="simplified", duration_s=5.0)
    in_memory = run_scenario(paper, plant="simplified", duration_s=5.0, log_file=False)
    a, b = dict(with_file.summary), dict(in_memory.summary)
    assert a.pop("wall_time_s") > 0 and b.pop("wall_time_s") > 0
    assert a == b
    with pytest.raises(ValueError, match="log_file"):
        run_scenario(paper, plant="simplified", duration_s=1.0, out_dir=Path("unused"), log_file=False)


def test_the_same_rows_give_the_same_bytes(tmp_path):
    """Twice the same, on either thread, by write_block or by append (rows buffered), in any blocking."""
    block = random_block(4, rows=240)
    reference = write(tmp_path / "a.csv", [block], background=False)
    assert write(tmp_path / "b.csv", [block], background=False) == reference
    assert write(tmp_path / "c.csv", [block[:7], block[7:100], block[100:]], background=True) == reference
    ticks = [block[k : k + 4] for k in range(0, 240, 4)]
    assert write(tmp_path / "d.csv", ticks, background=True, flush_every=7, append=True) == reference
    assert write(tmp_path / "e.csv", ticks, background=False, flush_every=1000, append=True) == reference
    assert reference.startswith((HEADER + "\n").encode()) and reference.count(b"\n") == 241
    assert logs.format_block(block).encode() == reference[len(HEADER) + 1 :]


def test_the_writer_keeps_its_own_copy_of_a_block(tmp_path):
    """The fast loop refills its block array after write_block: the queued block must not change."""
    block = random_block(5, rows=50)
    expected = write(tmp_path / "a.csv", [block], background=False)
    for order in "CF":  # log_rows gives the transpose of a C array (F order): its columns are contiguous
        buffer = block.copy(order=order)
        with logs.CsvLogWriter(tmp_path / f"{order}.csv", background=True) as writer:
            writer.write_block(buffer)
            buffer[:] = 7.0
        assert (tmp_path / f"{order}.csv").read_bytes() == expected, order


def test_blocks_waiting_for_the_thread_go_out_together_with_the_same_bytes(tmp_path, monkeypatch):
    """While the thread is busy the caller queues more blocks; it then formats them as one table."""
    import threading

    block = random_block(10, rows=60)
    expected = write(tmp_path / "ref.csv", [block], background=False)
    real, calls, started, busy = polars.DataFrame.write_csv, [], threading.Event(), threading.Event()

    def slow_write_csv(frame, sink, **options):
        calls.append(frame.height)
        if len(calls) == 1:
            started.set()
            busy.wait(10.0)
        return real(frame, sink, **options)

    monkeypatch.setattr(polars.DataFrame, "write_csv", slow_write_csv)
    with logs.CsvLogWriter(tmp_path / "log.csv", background=True) as writer:
        writer.write_block(block[:10])
        assert started.wait(10.0)
        for k in range(10, 60, 10):
            writer.write_block(block[k : k + 10])
        busy.set()
    assert (tmp_path / "log.csv").read_bytes() == expected
    assert calls[0] == 10 and calls[1:] == [50]


def test_flush_puts_everything_in_the_file(tmp_path):
    block = random_block(6, rows=12)
    with logs.CsvLogWriter(tmp_path / "log.csv", flush_every=100, background=True) as writer:
        for k in range(0, 12, 4):
            writer.append(block[k : k + 4])
        assert (tmp_path / "log.csv").read_bytes().count(b"\n") == 1  # buffered
        writer.flush()
        assert (tmp_path / "log.csv").read_bytes().count(b"\n") == 13


class Boom(RuntimeError):
    pass


def failing_write_csv(monkeypatch, after: int):
    """polars' write_csv that works ``after`` times, then writes half a block to its sink and raises."""
    real = polars.DataFrame.write_csv
    calls = []

    def write_csv(frame, sink, **options):
        calls.append(frame.height)
        if len(calls) <= after:
            return real(frame, sink, **options)
        real(frame.head(frame.height // 2), sink, **options)
        sink.write(b"12.5,3")  # and a torn row
        raise Boom("disk on fire")

    monkeypatch.setattr(polars.DataFrame, "write_csv", write_csv)
    return calls


def whole_rows(path: Path, rows: int) -> list[list[str]]:
    text = path.read_bytes()
    assert text.endswith(b"\n")
    table = cells(text)
    assert table[0] == list(logs.COLUMNS) and len(table) == 1 + rows
    assert all(len(row) == NCOL for row in table)
    return table


def test_a_failing_block_leaves_only_whole_rows_on_the_callers_thread(tmp_path, monkeypatch):
    block = random_block(7, rows=40)
    path = tmp_path / "log.csv"
    expected = write(tmp_path / "ok.csv", [block[:10]], background=False)
    failing_write_csv(monkeypatch, after=1)
    with logs.CsvLogWriter(path, background=False) as writer:
        writer.write_block(block[:10])
        with pytest.raises(Boom):
            writer.write_block(block[10:])
    whole_rows(path, 10)
    assert path.read_bytes() == expected


def test_a_failing_block_on_the_background_thread(tmp_path, monkeypatch):
    """The error comes back at the next write (or at close); nothing after the failed block is written."""
    block = random_block(8, rows=40)
    path = tmp_path / "log.csv"
    failing_write_csv(monkeypatch, after=1)
    writer = logs.CsvLogWriter(path, background=True)
    writer.write_block(block[:10])
    writer.flush()  # written (else the thread could take the next block with it)
    writer.write_block(block[10:20])  # fails on the thread
    with pytest.raises(Boom, match="disk on fire"):
        writer.flush()
    with pytest.raises(RuntimeError, match="earlier error"):
        writer.write_block(block[20:])
    writer.close()  # already reported: no second raise
    whole_rows(path, 10)

    path2 = tmp_path / "log2.csv"
    calls = failing_write_csv(monkeypatch, after=0)
    with pytest.raises(Boom):
        with logs.CsvLogWriter(path2, background=True) as writer:
            for k in range(0, 40, 4):
                writer.write_block(block[k : k + 4])  # may raise at any of these
    assert len(calls) == 1  # the first write failed (with the blocks queued by then): no later one was tried
    whole_rows(path2, 0)


@both_modes
def test_an_interrupt_keeps_the_buffered_rows(tmp_path, background):
    block = random_block(9, rows=12)
    path = tmp_path / "log.csv"
    with pytest.raises(KeyboardInterrupt):
        with logs.CsvLogWriter(path, flush_every=50, background=background) as writer:
            for k in range(0, 12, 4):
                writer.append(block[k : k + 4])
            raise KeyboardInterrupt
    whole_rows(path, 12)
    np.testing.assert_array_equal(logs.read_csv_log(path).to_numpy(float).view(np.uint64), block.view(np.uint64))


def test_a_log_of_the_old_format_reads_as_its_text():
    """Logs written before the library writer ("%.12g", 12 significant digits) load as before, value by value."""
    with FIXTURE.open(newline="") as f:
        text = list(csv.reader(f))
    old_columns = [c for c in logs.COLUMNS if c != "sync_progress"]  # the column came with synchronised timing
    assert text[0] == old_columns and len(text) == 9
    assert any("e-" in cell for row in text[1:] for cell in row)  # exponent notation in there
    log = logs.read_csv_log(FIXTURE)
    assert list(log.columns) == old_columns and len(log) == 8
    assert log["uav"].dtype == np.int64 and log["uav"].tolist() == [1, 2, 3, 4] * 2
    for j, name in enumerate(old_columns):
        expected = np.array([float(row[j]) for row in text[1:]])
        np.testing.assert_array_equal(log[name].to_numpy(dtype=float), expected, err_msg=name)
    pd.testing.assert_frame_equal(log, pd.read_csv(FIXTURE), check_exact=True)


def test_formation_analyze_reads_the_old_format(tmp_path):
    from testbed.analysis.analyze_log import analyze_log

    log = tmp_path / "old" / "log.csv"
    log.parent.mkdir()
    shutil.copy(FIXTURE, log)
    summary = analyze_log(log, tmp_path / "analysis", plots=False)
    with FIXTURE.open(newline="") as f:
        thrust = [float(row[logs.COLUMNS.index("thrust_cmd_n")]) for row in list(csv.reader(f))[1:]]
    assert summary["n_followers"] == 4 and summary["duration_s"] == 0.02
    assert summary["thrust_min_n"] == min(thrust) and summary["thrust_max_n"] == max(thrust)
    assert [f["slot"] for f in summary["per_follower"]] == [1, 2, 3, 4]


FULL_DISK_SCRIPT = """
import sys
import numpy as np
from testbed.files import log_csv as logs
from testbed.files.writing import OutputError
sys.path.insert(0, sys.argv[2])
from test_logs import random_block
background = sys.argv[3] == "background"
try:
    with logs.CsvLogWriter(sys.argv[1], background=background) as writer:
        for k in range(20):
            writer.write_block(random_block(k, rows=100))
except OutputError as exc:
    print("OutputError", exc)
"""


@both_modes
def test_a_full_file_keeps_every_whole_row_that_fitted(tmp_path, background):
    """A file size limit of 60 kB (RLIMIT_FSIZE, what a full disk does to a write) in the middle of a block:
    the rows of that block that still fit are in the file, the torn last one is cut, and the failure is one
    OutputError line naming the log."""
    import resource
    import signal
    import subprocess
    import sys

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of being killed
        resource.setrlimit(resource.RLIMIT_FSIZE, (60_000, 60_000))

    path = tmp_path / "log.csv"
    mode = "background" if background else "caller"
    args = [sys.executable, "-c", FULL_DISK_SCRIPT, str(path), str(Path(__file__).parent), mode]
    done = subprocess.run(args, capture_output=True, text=True, timeout=120, preexec_fn=limit)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("OutputError") and str(path) in done.stdout and "File too large" in done.stdout
    text = path.read_bytes()
    assert 60_000 - 2_000 < len(text) <= 60_000  # full to within a row (a row is under 2 kB)
    rows = len(text.splitlines()) - 1
    table = whole_rows(path, rows)
    assert rows % 100 != 0  # the failing block was salvaged row by row, not all or nothing
    expected = np.vstack([random_block(k, rows=100) for k in range(rows // 100 + 1)])[:rows]
    got = np.array([[float(v) for v in row] for row in table[1:]])
    np.testing.assert_array_equal(got.view(np.uint64), expected.view(np.uint64))


def test_cutting_the_tail_frees_room_in_whole_rows(tmp_path):
    path = tmp_path / "log.csv"
    write(path, [random_block(3, rows=50)], background=False)
    text = path.read_bytes()
    lengths = [len(line) + 1 for line in text.splitlines()]  # header, then 50 rows
    need = lengths[-1] + lengths[-2] + 1  # one byte more than the last two rows
    assert logs.cut_log_tail(path, need) == 3
    assert path.read_bytes() == text[: sum(lengths[:-3])]
    whole_rows(path, 47)
    assert logs.cut_log_tail(path, 10**9) == 47  # never the header
    assert path.read_bytes() == text[: lengths[0]]


def test_a_log_torn_by_a_killed_process_reads_as_its_whole_ticks(tmp_path):
    """A SIGKILL can stop the kernel inside a write (CI saw a torn last row): cut a log of 6 ticks of 4
    rows inside its last two ticks, the reader returns exactly the ticks that are whole.  The cuts: each side
    of every row's newline and at it (where the answer changes), and 300 bytes drawn among the other ~10,900
    (reading at every byte is too slow for the fast lane)."""
    block = random_block(4, rows=24)
    block[:, 0] = np.repeat(np.arange(6) * 0.02, 4)  # t: 4 rows per tick
    path = tmp_path / "log.csv"
    text = write(path, [block], background=False)
    ends = np.cumsum([len(line) + 1 for line in text.splitlines()])  # end of the header, then of each row
    near = {c for e in ends[16:] for c in (e - 2, e - 1, e, e + 1) if ends[16] <= c <= len(text)}
    drawn = np.random.default_rng(0).choice(np.arange(ends[16], len(text) + 1), size=300, replace=False)
    for cut in sorted(near | {int(c) for c in drawn}):
        path.write_bytes(text[:cut])
        rows = int(np.searchsorted(ends, cut, side="right")) - 1  # rows whose newline went in
        back = logs.read_csv_log(path)
        assert len(back) == rows - rows % 4, cut
        np.testing.assert_array_equal(back.to_numpy(float).view(np.uint64), block[: len(back)].view(np.uint64))


def test_a_ctrl_c_that_polars_raises_on_the_writer_thread_loses_no_row_and_is_no_writer_error(tmp_path, monkeypatch):
    """polars turns a SIGINT that arrives while it formats into a KeyboardInterrupt in the thread it formats
    on, besides passing it on to Python's handler in the main thread (CI saw it: the writer kept it as its
    error and raised it again when closed, after the flight had stopped cleanly, and the run lost its
    summary).  Made to happen here: the first formatting on the writer's thread raises KeyboardInterrupt.  The
    block is formatted again: the file has every row, the bytes of an undisturbed writer, and closing raises
    nothing."""
    block = random_block(5, rows=40)
    reference = write(tmp_path / "reference.csv", [block], background=False)
    real = logs._csv_bytes
    raised = []

    def once(cols, columns=logs.COLUMNS):
        if not raised:
            raised.append(True)
            raise KeyboardInterrupt
        return real(cols, columns)

    monkeypatch.setattr(logs, "_csv_bytes", once)
    path = tmp_path / "log.csv"
    writer = logs.CsvLogWriter(path, flush_every=50, background=True)
    try:
        writer.write_block(block)
        writer.close()
    except KeyboardInterrupt:  # not let out: pytest would stop the whole session
        pytest.fail("the writer raised the interruption polars saw on its thread")
    assert raised and path.read_bytes() == reference
