"""Session-scoped FMU builds for the vehicle tests."""

from pathlib import Path

import pytest

from fmus.build import build_fmu, build_fmu_from_sources

FIXTURES = Path(__file__).parent / "fixtures"


@pytest.fixture(scope="session")
def bmw_fmu(tmp_path_factory) -> Path:
    return build_fmu(tmp_path_factory.mktemp("bmw5"))


@pytest.fixture(scope="session")
def bicycle_fmu(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("bicycle") / "bicycle.fmu"
    return build_fmu_from_sources(FIXTURES / "bicycle_fmu", "bicycle", out)
