"""Fixtures of the FMU tests: the FMUs, built once per session into a temporary folder (the
vehicle FMU in its normal cache)."""

from __future__ import annotations

from pathlib import Path

import pytest

from fmus.build import build_fmu
from testbench.fmi.traffic import build_traffic_fmu


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fmus")


@pytest.fixture(scope="session")
def traffic_fmu(fmu_dir) -> Path:
    """The traffic FMU of scenario 3 (its cut-in is triggered by the ego's gap), 32 slots."""
    return build_traffic_fmu(fmu_dir / "traffic.fmu", "scenario3")


@pytest.fixture(scope="session")
def vehicle_fmu() -> Path:
    return build_fmu()
