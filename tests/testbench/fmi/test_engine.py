"""``testbench run --engine libcosim``: the closed loop as FMUs in libcosim gives the built-in
loop's run, to rounding with the same step ordering (``--exchange jacobi``; the planner FMU
finds the targets' Frenet coordinates from their world poses) and to millimetres with the
built-in loop's own."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from reports.table2 import FEATURES

SCENARIO_SECONDS = "12"  # scenario 1's first 12 s: its first lane change


def _run(tmp: Path, name: str, *options: str) -> tuple[dict, dict[str, np.ndarray]]:
    out = tmp / name
    subprocess.run([sys.executable, "-m", "testbench.cli", "run", str(tmp / "short.toml"),
                    "--out", str(out), *options], check=True, capture_output=True)
    with (out / "timeseries.csv").open() as f:
        rows = list(csv.DictReader(f))
    series = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    return json.loads((out / "run.json").read_text()), series


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[dict, dict]]:
    tmp = tmp_path_factory.mktemp("engine")
    from testbench.scenario import load

    text = Path(load("scenario1").path).read_text()
    lines = [f"duration = {SCENARIO_SECONDS}" if line.startswith("duration") else line
             for line in text.splitlines()]
    (tmp / "short.toml").write_text("\n".join(lines) + "\n")
    return {"libcosim": _run(tmp, "libcosim", "--engine", "libcosim"),
            "jacobi": _run(tmp, "jacobi", "--exchange", "jacobi"),
            "sequential": _run(tmp, "sequential")}


def test_libcosim_runs_the_built_in_loop_with_its_step_ordering(runs) -> None:
    (lc, lc_series), (jac, jac_series) = runs["libcosim"], runs["jacobi"]
    assert lc["engine"] == "libcosim" and lc["exchange"] == "jacobi"
    assert jac["engine"] == "builtin" and jac["exchange"] == "jacobi"
    assert lc["status"] == jac["status"] == "completed"
    assert lc_series["t"].size == jac_series["t"].size == 1201
    for column in ("x", "y", "yaw", "vx", "steering_wheel_angle", "brake_pedal", "s", "l",
                   "tracking_error"):
        np.testing.assert_allclose(lc_series[column], jac_series[column], rtol=0.0,
                                   atol=1e-9, err_msg=column)
    timing = set(lc["timing_metrics"])
    for name, value in lc["metrics"].items():
        if name not in timing and value is not None:
            assert value == pytest.approx(jac["metrics"][name], rel=1e-9, abs=1e-12), name
    assert lc["metrics"]["plan_cycles"] == 121  # 0 to 12 s at 10 Hz


def test_libcosim_matches_the_default_loop_to_a_centimetre(runs) -> None:
    """The step ordering alone separates them: the master applies each command one step
    (10 ms) later."""
    (lc, lc_series), (seq, seq_series) = runs["libcosim"], runs["sequential"]
    assert seq["exchange"] == "sequential"
    gap = np.hypot(lc_series["x"] - seq_series["x"], lc_series["y"] - seq_series["y"])
    assert 0.0 < gap.max() < 0.01
    assert lc_series["l"][-1] > 3.0  # the lane change is compared
    for feature in FEATURES[:4]:  # the driven features of Table 2 (computing time aside)
        for _, metric in feature.statistics:
            a, b = lc["metrics"][metric], seq["metrics"][metric]
            assert abs(a - b) <= 0.01 * abs(b) + 1e-6, (metric, a, b)


def test_the_ssp_export_holds_the_three_fmus_and_their_connections(tmp_path: Path) -> None:
    out = tmp_path / "s1.ssp"
    subprocess.run([sys.executable, "-m", "testbench.cli", "export", "scenario1", "--to",
                    "ssp", str(out)], check=True, capture_output=True)
    with zipfile.ZipFile(out) as archive:
        names = set(archive.namelist())
        root = ElementTree.fromstring(archive.read("SystemStructure.ssd"))
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    components = {c.get("name"): c.get("source")
                  for c in root.iterfind(".//ssd:Component", ns)}
    assert set(components) == {"vehicle", "planner", "traffic"}
    assert set(components.values()) <= names
    connections = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                    c.get("endConnector")) for c in root.iterfind(".//ssd:Connection", ns)}
    assert ("planner", "brake_pedal", "vehicle", "brake_pedal") in connections
    assert ("vehicle", "yaw_rate", "planner", "yaw_rate") in connections
    assert ("traffic", "target[31].valid", "planner", "target[31].valid") in connections
    assert len(connections) == 9 + 4 + 32 * 8 + 3
