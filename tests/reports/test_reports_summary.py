"""The PDF's summary page: run table, key configuration, relative run folders, dashes."""

from __future__ import annotations

from dataclasses import replace

import pytest
from matplotlib.text import Text
from pypdf import PdfReader

from reports.pdf import RUN_COLUMNS, run_table, summary_pages
from reports.runs import group_by_scenario, load_report_run

# with pytest-xdist, on one worker: these modules share the built report (session fixture)
pytestmark = pytest.mark.xdist_group("reports")


def _groups(run_dirs):
    return group_by_scenario([load_report_run(d) for d in run_dirs])


def _page_text(page):
    """Every text of the page: the free text and each cell of its tables."""
    cells = [cell.get_text() for ax in page.axes for table in ax.tables
             for cell in table.get_celld().values()]
    return "\n".join(t.get_text() for t in [*page.findobj(Text), *cells])


def test_summary_is_one_page_with_status_config_and_relative_folders(run_dirs):
    pages = summary_pages(_groups(run_dirs), [])
    assert len(pages) == 1
    text = _page_text(pages[0])
    for expected in ("completed", "stopped", "twotrack", "stanley", "simulated 6 s", "3.2",
                     "Np 20", "solver daqp", "w_dl 1500", "lateral margin 1 m", "QP ds 0.5 m",
                     "dddl_weight 50000", "targets 1", "planner rate 2 Hz", "ego set speed 30"):
        assert expected in text, expected
    for run_dir in run_dirs:
        assert run_dir.name in text
    assert str(run_dirs[0].parent) not in text


def test_missing_optional_keys_show_a_dash(run_dirs):
    run = load_report_run(run_dirs[0])
    info = {k: v for k, v in run.data.info.items() if k not in ("config", "versions")}
    metrics = {k: v for k, v in run.metrics.items() if k != "min_gap_m"}
    bare = replace(run, data=replace(run.data, info=dict(info, metrics=metrics)))
    text = _page_text(summary_pages(group_by_scenario([bare]), [])[0])
    for expected in ("duration —", "targets —", "Np —", "u_max —", "versions: not recorded"):
        assert expected in text, expected
    assert run_table(group_by_scenario([bare]))[0][RUN_COLUMNS.index("Min gap [m]")] == "—"


def test_long_notes_continue_on_a_second_page(run_dirs):
    pages = summary_pages(_groups(run_dirs), [f"note {k}" for k in range(100)])
    assert len(pages) == 2
    assert "note 99" in _page_text(pages[1])


def test_pdf_summary_page_text_holds_each_run_status(built):
    text = PdfReader(built.pdf).pages[0].extract_text()
    assert text.count("completed") == 4 and text.count("stopped") == 1
    assert "Planner comparison: summary" in text
