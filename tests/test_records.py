"""records.Record: loading a user's log from a frame, CSV, Parquet or .mat, and its checks.

Every malformed record gets a ValueError naming the column and the first bad row; nothing is
ever dropped, sorted or resampled unless asked.
"""

import importlib.util

import numpy as np
import pandas as pd
import pytest
import scipy.io

from frictionlib.records import MIN_RECORD_SAMPLES, Record
from frictionlib.text import sentinels

COLS = {"t": "time", "x": "pos", "u": "volt"}


def _frame(n=400, rate=1000.0):
    t = np.arange(n) / rate
    return pd.DataFrame({"time": t, "pos": 0.05 * np.sin(3 * t) + 0.01 * t,
                         "volt": 4.0 * np.cos(3 * t)})


def _error(frame, columns=COLS, **kw):
    with pytest.raises(ValueError) as info:
        Record.from_frame(frame, columns, **{"K": 0.667, **kw})
    return str(info.value)


def test_a_good_frame_keeps_every_row_and_value():
    df = _frame()
    rec = Record.from_frame(df, COLS, K=0.667)
    assert rec.n == len(df)
    assert np.array_equal(rec.t, df.time.to_numpy()) and np.array_equal(rec.x, df.pos)
    assert np.array_equal(rec.u, df.volt) and rec.force is None
    assert rec.sample_rate == pytest.approx(1000.0, rel=1e-12)
    assert np.allclose(rec.drive_force, 0.667 * df.volt)


def test_missing_column_names_it_and_lists_the_columns():
    msg = _error(_frame().drop(columns="volt"))
    assert "'volt'" in msg and "missing" in msg and "'time', 'pos'" in msg


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_value_names_column_and_first_row(bad):
    df = _frame()
    df.loc[[123, 300], "pos"] = bad
    msg = _error(df)
    assert "column 'pos'" in msg and "row 123" in msg and "2 such rows" in msg
    assert "nothing was dropped" in msg
    # Notebook 05b shows these messages in a table: words ("a missing value", "+∞"), no token.
    assert not sentinels(msg) and ("missing value" in msg or "∞" in msg)


def test_text_in_a_numeric_column_names_the_row():
    df = _frame().astype({"volt": object})
    df.loc[77, "volt"] = "n/a"
    msg = _error(df)
    assert "column 'volt'" in msg and "row 77" in msg and "'n/a'" in msg


def test_time_going_backwards_names_the_row():
    df = _frame()
    df.loc[200, "time"] = df.loc[198, "time"]
    msg = _error(df)
    assert "column 'time'" in msg and "row 200" in msg and "strictly increasing" in msg


def test_a_gap_in_time_is_not_uniform_and_names_the_row():
    df = _frame().drop(index=range(150, 155)).reset_index(drop=True)
    msg = _error(df)
    assert "column 'time'" in msg and "row 150" in msg and "not uniform" in msg
    assert "Resample explicitly" in msg


def test_jitter_below_the_tolerance_is_accepted_unchanged():
    df = _frame()
    # Every other sample 2 µs late: steps of 1.002 and 0.998 ms, 0.2 % off, under the 1 %
    # tolerance (UNIFORM_TOLERANCE) — a real logger's jitter.
    df["time"] += 2e-6 * (np.arange(len(df)) % 2)
    rec = Record.from_frame(df, COLS, K=0.667)
    assert np.array_equal(rec.t, df.time.to_numpy())


@pytest.mark.parametrize("column,role", [("pos", "x"), ("volt", "u")])
def test_a_constant_signal_is_refused_naming_the_column(column, role):
    df = _frame()
    df[column] = 1.25
    msg = _error(df)
    assert f"column {column!r} ({role}) is constant" in msg and "row 0" in msg


def test_too_few_samples_names_the_time_column():
    msg = _error(_frame(n=MIN_RECORD_SAMPLES - 1))
    assert "column 'time'" in msg and f"rows 0–{MIN_RECORD_SAMPLES - 2}" in msg


def test_input_must_be_voltage_with_k_or_force_without():
    df = _frame()
    assert "force constant" in _error(df, K=None)
    with pytest.raises(ValueError, match="leave it out"):
        Record.from_frame(df, {"t": "time", "x": "pos", "force": "volt"}, K=0.667)
    with pytest.raises(ValueError, match="exactly one of u"):
        Record.from_frame(df.assign(F=1.0), {"t": "time", "x": "pos", "u": "volt", "force": "F"},
                          K=0.667)
    with pytest.raises(ValueError, match="unknown role"):
        Record.from_frame(df, {**COLS, "speed": "pos"}, K=0.667)


def test_encoder_counts_need_their_size_and_become_metres():
    df = _frame()
    df["enc"] = np.round(df.pos / 4.5e-5)
    cols = {"t": "time", "counts": "enc", "u": "volt"}
    with pytest.raises(ValueError, match="count_size"):
        Record.from_frame(df, cols, K=0.667)
    rec = Record.from_frame(df, cols, K=0.667, count_size=4.5e-5)
    assert rec.resolution == 4.5e-5
    assert np.array_equal(rec.x, df.enc.to_numpy() * 4.5e-5)


def test_resampling_happens_only_when_asked_and_holds_the_input():
    df = _frame().drop(index=range(150, 155)).reset_index(drop=True)
    rec = Record.from_frame(df, COLS, K=0.667, resample=500.0)
    assert rec.sample_rate == pytest.approx(500.0) and "resampled to 500 Hz" in rec.source
    # Position: linear interpolation; input: the value logged at or before each new time.
    t = df.time.to_numpy()
    assert np.allclose(rec.x, np.interp(rec.t, t, df.pos))
    idx = np.searchsorted(t, rec.t + 1e-15, side="right") - 1
    assert np.array_equal(rec.u, df.volt.to_numpy()[idx])
    half = Record.from_frame(_frame(), COLS, K=0.667).resample(250.0)
    assert half.n == 100


def test_segment_is_an_explicit_cut():
    rec = Record.from_frame(_frame(), COLS, K=0.667)
    part = rec.segment(0.1, 0.2)
    assert part.n == 101 and part.t[0] == pytest.approx(0.1) and rec.n == 400


def test_csv_reader_matches_the_frame_and_reports_bad_rows(tmp_path):
    df = _frame()
    path = tmp_path / "log.csv"
    path.write_text("# a comment line\n" + df.to_csv(index=False), encoding="utf-8")
    rec = Record.from_csv(path, COLS, K=0.667)
    assert rec.n == len(df) and np.allclose(rec.x, df.pos, rtol=1e-15)
    assert rec.name == "log"
    df.loc[42, "pos"] = np.nan
    df.to_csv(path, index=False)
    with pytest.raises(ValueError, match="row 42"):
        Record.load(path, COLS, K=0.667)


def test_mat_reader_takes_k_from_a_variable(tmp_path):
    df = _frame()
    path = tmp_path / "log.mat"
    scipy.io.savemat(path, {"time": df.time.to_numpy()[:, None], "pos": df.pos.to_numpy(),
                            "volt": df.volt.to_numpy(), "gain": 35.15})
    rec = Record.load(path, COLS, K="gain")
    assert rec.K == 35.15 and rec.n == len(df)
    with pytest.raises(ValueError, match="scalar variable"):
        Record.from_mat(path, COLS, K="nope")


def test_parquet_needs_pyarrow_and_says_how_to_get_it(tmp_path):
    path = tmp_path / "log.parquet"
    path.write_bytes(b"PAR1")  # the reader never gets that far without an engine
    if importlib.util.find_spec("pyarrow") or importlib.util.find_spec("fastparquet"):
        _frame().to_parquet(path)
        assert Record.load(path, COLS, K=0.667).n == 400
    else:
        with pytest.raises(ImportError, match="pip install pyarrow"):
            Record.load(path, COLS, K=0.667)


def test_bad_files_give_clear_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        Record.load(tmp_path / "absent.csv", COLS, K=0.667)
    (tmp_path / "log.xlsx").write_text("x")
    with pytest.raises(ValueError, match="unknown file type"):
        Record.load(tmp_path / "log.xlsx", COLS, K=0.667)
    bad = tmp_path / "bad.mat"
    bad.write_text("not a mat file")
    with pytest.raises(ValueError, match="not a readable .mat"):
        Record.load(bad, COLS, K=0.667)


# -- the encoder count read from the data (issue 25, item 2) ------------------------------------

def test_encoder_step_reads_the_count_of_a_quantised_position():
    from frictionlib.records import encoder_step
    rng = np.random.default_rng(4)
    count = 4.537856e-5
    x = count * np.floor(np.cumsum(rng.normal(0.0, 0.3, 3000)) + 0.37)
    # Read back to 1e-9 relative: the increments are exact multiples up to float rounding.
    assert encoder_step(x) == pytest.approx(count, rel=1e-9)
    # A CSV with six significant digits keeps every increment within 1e-4 count of a whole one.
    assert encoder_step(np.round(x, 10)) == pytest.approx(count, rel=1e-5)


def test_encoder_step_refuses_positions_that_are_not_quantised():
    from frictionlib.records import encoder_step
    rng = np.random.default_rng(5)
    count = 1e-5
    x = count * np.floor(np.cumsum(rng.normal(0.0, 0.3, 3000)))
    assert encoder_step(np.sin(np.linspace(0, 5, 1000))) is None          # exact
    assert encoder_step(x + rng.normal(0.0, 0.1 * count, x.size)) is None  # noisy counts
    assert encoder_step(np.zeros(100)) is None                              # never moves
    rec = Record(t=np.arange(x.size) / 1e3, x=x, u=np.sin(np.arange(x.size) / 50.0), K=1.0)
    assert rec.with_resolution(encoder_step(rec.x)).resolution == pytest.approx(count)
