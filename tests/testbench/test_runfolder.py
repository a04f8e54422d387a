"""The run-folder readers: round trips and named errors for damaged files."""

from __future__ import annotations

import numpy as np
import pytest

from testbench.runfolder import RunFolderError, read_csv, write_csv

COLUMNS = ("t", "x", "id")


def _write(path, n=5):
    t = np.linspace(0.0, 0.04, n)
    write_csv(path, COLUMNS, {"t": t, "x": t * 3.0 + 0.1, "id": [f"tg{i}" for i in range(n)]})
    return t


def test_csv_round_trip_is_exact(tmp_path):
    path = tmp_path / "a.csv"
    t = _write(path)
    back = read_csv(path, COLUMNS)
    np.testing.assert_array_equal(back["t"], t)  # repr() of floats round-trips bit for bit
    np.testing.assert_array_equal(back["x"], t * 3.0 + 0.1)
    assert list(back["id"]) == [f"tg{i}" for i in range(5)]


def test_row_cut_inside_a_number_is_reported(tmp_path):
    path = tmp_path / "a.csv"
    _write(path)
    data = path.read_bytes().rstrip(b"\n")
    path.write_bytes(data[:-2])  # the last row loses the end of its last field
    with pytest.raises(RunFolderError, match=r"a\.csv: last line does not end with a newline"):
        read_csv(path, COLUMNS)


def test_short_row_is_reported_with_its_line(tmp_path):
    path = tmp_path / "a.csv"
    _write(path)
    lines = path.read_text().splitlines()
    lines[3] = lines[3].rsplit(",", 1)[0]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(RunFolderError, match=r"a\.csv: line 4 has 2 fields, expected 3"):
        read_csv(path, COLUMNS)


def test_missing_column_is_named(tmp_path):
    path = tmp_path / "a.csv"
    _write(path)
    with pytest.raises(RunFolderError, match=r"columns yaw missing"):
        read_csv(path, ("t", "yaw"))
