"""The comparison PDF: summary page(s), every figure, and the Table 2 page(s)."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from reports.figures import new_figure
from reports.runs import ScenarioGroup
from reports.table2 import Table2Row, table2_grid

PAGE_SIZE = (8.27, 11.69)  # A4 portrait [in]
LINES_PER_PAGE = 80
ROWS_PER_PAGE = 45
_WRAP = 110


def summary_lines(groups: list[ScenarioGroup], notes: list[str]) -> list[str]:
    """The summary as text lines: runs and their status, configuration, versions, notes."""
    lines = ["Scenarios: " + ", ".join(g.scenario for g in groups), "", "Runs:"]
    for group in groups:
        for run in group.runs:
            info = run.data.info
            lines.append(f"  {group.scenario} / {run.planner}: status {info['status']}"
                         f"{' (' + info['message'] + ')' if info['message'] else ''}; "
                         f"vehicle {info['vehicle']}, controller {info['controller']}; "
                         f"{run.data.path}")
    lines += ["", "Configuration:"]
    for group in groups:
        for run in group.runs:
            config = json.dumps(run.data.info.get("config", {}), sort_keys=True)
            lines.append(f"  {group.scenario} / {run.planner}: {config}")
    versions: dict[str, str] = {}
    for group in groups:
        for run in group.runs:
            versions.update({k: str(v) for k, v in (run.data.info.get("versions") or {}).items()})
    lines += ["", "Package versions: " + (", ".join(f"{k} {v}" for k, v in sorted(versions.items()))
                                        or "not recorded")]
    if notes:
        lines += ["", "Notes:", *(f"  {note}" for note in notes)]
    wrapped: list[str] = []
    for line in lines:
        indent = " " * (len(line) - len(line.lstrip()) + 4)
        wrapped += textwrap.wrap(line, _WRAP, subsequent_indent=indent) or [""]
    return wrapped


def _chunks(items: list, size: int) -> list[list]:
    return [items[k:k + size] for k in range(0, len(items), size)] or [[]]


def text_pages(title: str, lines: list[str]) -> list[Figure]:
    """Pages of monospaced text, :data:`LINES_PER_PAGE` lines each."""
    pages = []
    for chunk in _chunks(lines, LINES_PER_PAGE):
        fig, (ax,) = new_figure(PAGE_SIZE)
        ax.axis("off")
        ax.set_title(title, loc="left", fontsize="large")
        ax.text(0.0, 1.0, "\n".join(chunk), family="monospace", fontsize=6.5, va="top",
                transform=ax.transAxes)
        pages.append(fig)
    return pages


def table_pages(rows: list[Table2Row]) -> list[Figure]:
    """Table 2 pages: ours beside the paper's values, :data:`ROWS_PER_PAGE` rows each."""
    header, cells = table2_grid(rows)
    pages = []
    for chunk in _chunks(cells, ROWS_PER_PAGE):
        fig, (ax,) = new_figure(PAGE_SIZE)
        ax.axis("off")
        ax.set_title("Table 2: our runs beside the paper's values", loc="left")
        if chunk:
            table = ax.table(cellText=chunk, colLabels=header, loc="upper center",
                             cellLoc="left")
            table.auto_set_font_size(False)
            table.set_fontsize(6.5)
            table.auto_set_column_width(list(range(len(header))))
        pages.append(fig)
    return pages


def write_pdf(path: Path, groups: list[ScenarioGroup], figures: list[Figure],
              rows: list[Table2Row], notes: list[str]) -> Path:
    """Write the summary, ``figures`` in order and the Table 2 pages to ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    pages = [*text_pages("Planner comparison: summary", summary_lines(groups, notes)),
             *figures, *table_pages(rows)]
    with PdfPages(path) as pdf:
        for page in pages:
            pdf.savefig(page)
    return path
