"""Every class of bad input ends with exit 2 and ``FILE: key: expectation`` before any
simulation starts, without a traceback (issue "Bad inputs": hangs, memory errors, bad
``--out``, accepted nonsense, messages without file or key)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from testbench.cli import main

ROOT = Path(__file__).parents[2]
BASE = """
name = "{name}"
duration = {duration}
[rates]
planner_hz = {planner_hz}
controller_hz = {controller_hz}
[road]
lanes = 2
segments = [{{ type = "straight", length = {length} }}]
[ego]
lane = 0
s0 = {s0}
speed_kmh = 100.0
"""
DEFAULTS = {"name": "bad", "duration": 10.0, "planner_hz": 10.0, "controller_hz": 100.0,
            "length": 1000.0, "s0": 0.0}


def _file(tmp_path: Path, extra: str = "", **fields: object) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(BASE.format(**{**DEFAULTS, **fields}) + extra)
    return path


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    """The real command line in a fresh process (bounded by a timeout, so a hang fails)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "testbench.cli", *args], capture_output=True,
                          text=True, timeout=60, env=env, cwd=ROOT)


def _assert_bad(result: subprocess.CompletedProcess[str], file: Path | str, key: str) -> None:
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert f"{file}: {key}: " in result.stderr


@pytest.mark.parametrize(("fields", "key", "expected"), [
    ({"length": 1e9}, "road.segments[0].length", "a length in (0, 100000] m"),
    ({"duration": 1e7}, "duration", "a duration in (0, 3600] s"),
    ({"controller_hz": 1e7}, "rates.controller_hz", "a rate in [1, 1000] Hz"),
])
def test_sizes_that_would_exhaust_memory_are_refused_in_a_subprocess(tmp_path, fields, key,
                                                                    expected):
    path = _file(tmp_path, **fields)
    result = _cli("run", str(path), "--out", str(tmp_path / "run"))
    _assert_bad(result, path, key)
    assert expected in result.stderr
    assert not (tmp_path / "run").exists()


def test_a_million_targets_fail_on_the_file_size_without_parsing(tmp_path):
    path = _file(tmp_path, "".join(
        f'[[targets]]\nid = "T{i}"\nlane = 1\ns0 = {i * 0.001:.3f}\nspeed_kmh = 80.0\n'
        for i in range(1_000_000)))
    result = _cli("run", str(path), "--out", str(tmp_path / "run"))
    _assert_bad(result, path, "(file)")
    assert "at most 256 KiB" in result.stderr


def test_too_many_targets_and_validation_is_not_quadratic(tmp_path, capsys):
    # 101 targets fit in the file size but not in the target limit
    many = "".join(f'[[targets]]\nid = "T{i}"\nlane = 1\ns0 = {10.0 * i}\nspeed_kmh = 80.0\n'
                   for i in range(101))
    path = _file(tmp_path, many)
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2
    assert f"{path}: targets: expected at most 100 targets, got 101" in capsys.readouterr().err
    # duplicate ids are named with both indices (a set, not ids[:i])
    dup = "".join(f'[[targets]]\nid = "T{i % 50}"\nlane = 1\ns0 = {10.0 * i}\n'
                  f'speed_kmh = 80.0\n' for i in range(60))
    path = _file(tmp_path, dup)
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2
    assert "targets[50].id: a unique id; 'T0' is also targets[0].id" in capsys.readouterr().err


def test_vehicle_steps_limit_bounds_the_log(tmp_path, capsys):
    targets = "".join(f'[[targets]]\nid = "T{i}"\nlane = 1\ns0 = {20.0 * i}\n'
                      f'speed_kmh = 80.0\n' for i in range(40))
    # 3600 s x 100 Hz x 41 vehicles = 14.76 million > 10 million logged vehicle steps
    path = _file(tmp_path, targets, duration=3600.0, length=50_000.0)
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2
    assert ("duration: expected duration x rates.controller_hz x (1 + targets) at most "
            "10,000,000") in capsys.readouterr().err


@pytest.mark.parametrize(("fields", "extra", "key"), [
    ({"s0": 1e300}, "", "ego.s0"),
    ({"planner_hz": 1e-9}, "", "rates.planner_hz"),
    ({}, "[controller.speed]\nspeed_gain = nan\n", "controller.speed.speed_gain"),
    ({}, "[controller.stanley]\ngain = inf\n", "controller.stanley.gain"),
    ({}, "[controller]\nmax_steering_wheel_angle = -1.0\n", "controller.max_steering_wheel_angle"),
    ({}, "[controller.minimal_risk]\ndecel = 5.0\n", "controller.minimal_risk.decel"),
    ({}, "[monitors]\nheading_limit = 0.0\n", "monitors.heading_limit"),
    ({}, "[planner.proposed.mpc]\nhorizon = 0\n", "planner.proposed.mpc.horizon"),
    ({}, "[planner.proposed.mpc]\nhorizon = 100000000\n", "planner.proposed.mpc.horizon"),
    ({}, '[planner.proposed.mpc]\nsolver = "gurobi"\n', "planner.proposed.mpc.solver"),
    ({"name": "x" * 10_000_000}, "", "name"),
])
def test_accepted_nonsense_is_refused_with_file_and_dotted_key(tmp_path, capsys, fields,
                                                              extra, key):
    path = _file(tmp_path, extra, **fields) if "name" not in fields else None
    if path is None:  # a 10 MB name would also break the file size limit: write it short
        path = tmp_path / "bad.toml"
        path.write_text(BASE.format(**{**DEFAULTS, "name": "x" * 200}))
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {key}: " in err, err
    assert "expected" in err


def test_a_binary_file_is_named(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"name = \"x\"\n\xff\xfe\x00\x01binary")
    result = _cli("run", str(path))
    _assert_bad(result, path, "(file)")
    assert "expected a UTF-8 text file (TOML); byte 0xff at offset 11" in result.stderr


def test_bad_out_is_found_before_the_run(tmp_path, capsys):
    scenario = _file(tmp_path)
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    assert main(["run", str(scenario), "--out", str(a_file)]) == 2
    assert f"{a_file}: --out: expected a directory, but it is a file" in capsys.readouterr().err
    below = a_file / "run"
    assert main(["run", str(scenario), "--out", str(below)]) == 2
    assert f"{below}: --out: expected a directory that can be created, but {a_file} is a " \
           f"file" in capsys.readouterr().err
    long_name = tmp_path / ("x" * 300)
    assert main(["run", str(scenario), "--out", str(long_name)]) == 2
    assert "--out: expected a directory that can be created and written (File name too " \
           "long)" in capsys.readouterr().err


def test_unwritable_out_is_found_before_the_run(tmp_path, capsys):
    scenario = _file(tmp_path)
    if os.geteuid() == 0:  # root writes past permission bits; sysfs takes no new folder at all
        out = Path("/sys") / f"testbench-{tmp_path.name}"
    else:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        out = locked / "run"
    assert main(["run", str(scenario), "--out", str(out)]) == 2
    assert "--out: expected a directory that can be created and written" in (
        capsys.readouterr().err)
