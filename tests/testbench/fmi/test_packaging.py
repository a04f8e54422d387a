"""The Python FMU build: cached by content, rebuilt when its inputs change, and nothing of
the build left behind in the building interpreter."""

from __future__ import annotations

import sys
import zipfile

from testbench.fmi import packaging
from testbench.fmi.traffic import SLAVE_SOURCE, build_traffic_fmu


def stamp(path):
    return path.with_suffix(".fmu.sha256").read_text().strip()


def test_the_fmu_is_rebuilt_only_when_an_input_changes(tmp_path):
    out = tmp_path / "t.fmu"
    build_traffic_fmu(out, "scenario1", max_targets=2)
    first, built = stamp(out), out.stat().st_mtime_ns
    assert build_traffic_fmu(out, "scenario1", max_targets=2) == out
    assert (stamp(out), out.stat().st_mtime_ns) == (first, built)  # reused
    build_traffic_fmu(out, "scenario1", max_targets=3)  # an option
    assert stamp(out) != first
    assert 'name="target[2].valid"' in zipfile.ZipFile(out).read("modelDescription.xml").decode()
    second = stamp(out)
    changed = tmp_path / SLAVE_SOURCE.name  # the slave's source
    changed.write_text(SLAVE_SOURCE.read_text() + "\n# changed\n")
    options = packaging.read_options(_unpacked(out, tmp_path / "unpacked"))
    packaging.build_python_fmu(changed, out, options=options)
    assert stamp(out) not in (first, second)


def test_the_fmu_carries_the_environment_and_the_build_leaves_none_of_itself(tmp_path):
    out = build_traffic_fmu(tmp_path / "t.fmu", "scenario1", max_targets=1)
    names = zipfile.ZipFile(out).namelist()
    for name in ("traffic_slave.py", "testbench_fmu_environment.py", "environment.json",
                 "options.json", "slavemodule.txt"):
        assert f"resources/{name}" in names
    assert "binaries/linux64/TestbenchTraffic.so" in names
    assert "traffic_slave" not in sys.modules
    assert not [p for p in sys.path if "python-fmu-" in p]


def _unpacked(fmu, folder):
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    return folder / "resources"
