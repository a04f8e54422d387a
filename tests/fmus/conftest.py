"""Session-scoped build of the two-track FMU for the FMU tests."""

from pathlib import Path

import pytest

from fmus.build import build_fmu


@pytest.fixture(scope="session")
def bmw_fmu(tmp_path_factory) -> Path:
    return build_fmu(tmp_path_factory.mktemp("bmw5"))
