"""The built report: PDF pages, PNG sizes, animations, skipped figures."""

from __future__ import annotations

import re

import pytest
from PIL import Image
from synthetic_report_runs import ANIMATION_FRAMES

from reports import build_report
from reports.animation import ANIMATION_DPI, ANIMATION_SIZE
from reports.figures import DPI
from reports.runs import load_report_run
from reports.snapshot import default_instants, snapshot_figsize
from reports.timeseries_plots import BIRDSEYE_FIGSIZE, COMPUTE_FIGSIZE, SIGNAL_FIGSIZE

SCENARIO_FIGURES = {
    "lat_acc_jerk": SIGNAL_FIGSIZE,
    "curvature_steering": SIGNAL_FIGSIZE,
    "birdseye": BIRDSEYE_FIGSIZE,
}


def _pixels(size):
    return round(size[0] * DPI), round(size[1] * DPI)


def _expected_pngs(built):
    """File -> pixel size: scenario1 has both planners and plan times, scenario3 neither."""
    expected = {}
    for folder, planners, timed in (("scenario1", ("proposed", "baseline"), True),
                                    ("scenario3", ("proposed",), False)):
        for name, size in SCENARIO_FIGURES.items():
            expected[built.out_dir / folder / f"{name}.png"] = _pixels(size)
        if timed:
            expected[built.out_dir / folder / "compute_time.png"] = _pixels(COMPUTE_FIGSIZE)
        for planner in planners:
            run_dir = next(d for d in built.run_dirs
                           if d.name == f"s{folder[-1]}_{planner}")
            count = len(default_instants(load_report_run(run_dir).data.plans))
            expected[built.out_dir / folder / f"snapshot_{planner}.png"] = _pixels(
                snapshot_figsize(count))
    return expected


def test_every_png_decodes_at_figsize_times_dpi(built):
    expected = _expected_pngs(built)
    assert sorted(built.out_dir.rglob("*.png")) == sorted(expected)
    for path, size in expected.items():
        with Image.open(path) as image:
            image.load()
            assert image.format == "PNG"
            assert image.size == size, path.name


def test_pdf_has_summary_figures_and_table_pages(built):
    data = built.pdf.read_bytes()
    assert data.startswith(b"%PDF")
    pages = len(re.findall(rb"/Type\s*/Page\b(?!s)", data))
    figures = len(_expected_pngs(built))
    assert pages == 1 + figures + 1  # summary, every figure, one Table 2 page


def test_compute_time_figure_skipped_without_plan_times(built):
    assert not (built.out_dir / "scenario3" / "compute_time.png").exists()
    assert (built.out_dir / "scenario1" / "compute_time.png").is_file()


def test_animation_is_a_gif_with_capped_frames(built):
    for planner in ("proposed", "baseline"):
        with Image.open(built.out_dir / "scenario1" / f"animation_{planner}.gif") as gif:
            assert gif.format == "GIF"
            assert gif.n_frames == ANIMATION_FRAMES
            assert gif.size == (round(ANIMATION_SIZE[0] * ANIMATION_DPI),
                                round(ANIMATION_SIZE[1] * ANIMATION_DPI))


def test_no_run_folders_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="no run folders"):
        build_report([], tmp_path)


def test_two_runs_of_same_scenario_and_planner_are_refused(built, tmp_path):
    with pytest.raises(ValueError, match="one run per planner"):
        build_report([built.run_dirs[0], built.run_dirs[0]], tmp_path, animation_frames=0)
