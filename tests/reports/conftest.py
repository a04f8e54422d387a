"""Shared synthetic run folders and one report built from them (built once per session)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest
from synthetic_report_runs import ANIMATION_FRAMES, write_synthetic_run

from reports import build_report


@dataclass(frozen=True)
class BuiltReport:
    run_dirs: list[Path]
    out_dir: Path
    pdf: Path


@pytest.fixture(scope="session")
def run_dirs(tmp_path_factory) -> list[Path]:
    """scenario1 with both planners and both drivers (with plan times), scenario3 proposed
    with Stanley only (without plan times, stopped, written as before the planned-path
    metrics existed)."""
    root = tmp_path_factory.mktemp("runs")
    return [
        write_synthetic_run(root / "s1_proposed", "scenario1", "proposed"),
        write_synthetic_run(root / "s1_baseline", "scenario1", "baseline"),
        write_synthetic_run(root / "s1_proposed_pp", "scenario1", "proposed",
                            controller="pure-pursuit"),
        write_synthetic_run(root / "s1_baseline_pp", "scenario1", "baseline",
                            controller="pure-pursuit"),
        write_synthetic_run(root / "s3_proposed", "scenarios/scenario3.toml", "proposed",
                            plan_times=False, status="stopped", legacy=True),
    ]


@pytest.fixture(scope="session")
def built(run_dirs, tmp_path_factory) -> BuiltReport:
    out = tmp_path_factory.mktemp("report")
    pdf = build_report(run_dirs, out, animation_frames=ANIMATION_FRAMES)
    return BuiltReport(run_dirs, out, pdf)
