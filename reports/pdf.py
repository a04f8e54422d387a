"""The comparison PDF: a summary page, every figure, and the Table 2 page(s)."""

from __future__ import annotations

import os
import textwrap
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from reports.figures import new_figure
from reports.runs import ReportRun, ScenarioGroup
from reports.table2 import Table2Row, format_number, table2_grid

PAGE_SIZE = (8.27, 11.69)  # A4 portrait [in]
LINES_PER_PAGE = 80
ROWS_PER_PAGE = 45
_WRAP = 110
_MESSAGE_WIDTH = 32
_DASH = "—"

RUN_COLUMNS = ("Scenario", "Planner", "Vehicle", "Controller", "Status", "Message",
               "Min gap [m]", "Plan time mean [ms]")

Setting = tuple[str, str, str]
"""A key setting shown on the summary: (label, dotted path in a config section, unit)."""

SCENARIO_SETTINGS: tuple[Setting, ...] = (
    ("duration", "duration", "s"), ("planner rate", "rates.planner_hz", "Hz"),
    ("controller rate", "rates.controller_hz", "Hz"), ("vehicle rate", "rates.vehicle_hz", "Hz"),
    ("ego set speed", "ego.set_speed", "m/s"),
)
PLANNER_SETTINGS: dict[str, tuple[Setting, ...]] = {
    "proposed": (
        ("Np", "mpc.horizon", ""), ("solver", "mpc.solver", ""), ("w_l", "mpc.w_l", ""),
        ("w_dl", "mpc.w_dl", ""), ("w_ddl", "mpc.w_ddl", ""), ("w_end", "mpc.w_end", ""),
        ("w_u", "mpc.w_u", ""), ("u_max", "mpc.u_max", ""),
        ("delta_dl_max", "mpc.delta_dl_max", ""), ("delta_ddl_max", "mpc.delta_ddl_max", ""),
        ("lateral margin", "safety.lateral_margin", "m"),
        ("longitudinal min", "safety.longitudinal_min", "m"),
        ("time gap", "safety.time_gap", "s"),
    ),
    "baseline": (
        ("QP ds", "qp.ds", "m"), ("l_weight", "qp.l_weight", ""),
        ("dl_weight", "qp.dl_weight", ""), ("ddl_weight", "qp.ddl_weight", ""),
        ("dddl_weight", "qp.dddl_weight", ""), ("end_l_weight", "qp.end_l_weight", ""),
    ),
}
"""Key settings of each planner's ``config.planner`` section; other planners show none."""


def _lookup(tree: Any, path: str) -> Any:
    """The value at dotted ``path`` in nested dicts, None where any key is missing."""
    for key in path.split(".") if path else ():
        tree = tree.get(key) if isinstance(tree, dict) else None
    return tree


def _text(value: Any, unit: str = "") -> str:
    """A value as shown on the summary: whole numbers in full, others to four digits, a dash
    when missing."""
    if value is None or value == "":
        return _DASH
    shown = str(value)
    if isinstance(value, int | float) and not isinstance(value, bool):
        shown = str(int(value)) if float(value).is_integer() else format_number(float(value))
    return f"{shown} {unit}" if unit else shown


def _settings(section: Any, settings: tuple[Setting, ...]) -> str:
    return ", ".join(f"{label} {_text(_lookup(section, path), unit)}"
                     for label, path, unit in settings)


def _scenario_config(run: ReportRun) -> str:
    scenario = _lookup(run.data.info, "config.scenario")
    targets = _lookup(scenario, "targets")
    count = len(targets) if isinstance(targets, list) else None
    return f"{_settings(scenario, SCENARIO_SETTINGS)}, targets {_text(count)}"


def _planner_config(run: ReportRun) -> str:
    settings = PLANNER_SETTINGS.get(run.planner)
    if settings is None:
        return "no key settings listed for this planner"
    return _settings(_lookup(run.data.info, "config.planner"), settings)


def _shared(label: str, texts: dict[str, str]) -> list[str]:
    """One line ``label: text`` when every run agrees, else one line per run (``texts`` keys)."""
    if len(set(texts.values())) == 1:
        return [f"  {label}: {next(iter(texts.values()))}"]
    return [f"  {label} ({key}): {text}" for key, text in texts.items()]


def relative_run_folders(runs: list[ReportRun]) -> list[str]:
    """Run folder paths relative to the common parent of all run folders (no machine prefix)."""
    folders = [run.data.path.resolve() for run in runs]
    try:
        parent = Path(os.path.commonpath([folder.parent for folder in folders]))
    except ValueError:  # no common parent (e.g. different drives): folder names only
        return [folder.name for folder in folders]
    return [folder.relative_to(parent).as_posix() for folder in folders]


def run_table(groups: list[ScenarioGroup]) -> list[list[str]]:
    """One row of :data:`RUN_COLUMNS` per run."""
    rows = []
    for group in groups:
        for run in group.runs:
            info, metrics = run.data.info, run.metrics
            mean = metrics.get("plan_time_mean_s")
            rows.append([
                group.scenario, run.planner, _text(info.get("vehicle")),
                _text(info.get("controller")), _text(info.get("status")),
                textwrap.shorten(_text(info.get("message")), _MESSAGE_WIDTH, placeholder="…"),
                _text(metrics.get("min_gap_m")), _text(None if mean is None else 1e3 * mean),
            ])
    return rows


def summary_lines(groups: list[ScenarioGroup], notes: list[str]) -> list[str]:
    """The text below the run table: key configuration, versions, where the rest is, notes."""
    runs = [run for group in groups for run in group.runs]
    lines = ["Key configuration", "", "Scenario:"]
    for group in groups:
        lines += _shared(group.title, {r.planner: _scenario_config(r) for r in group.runs})
    lines += ["", "Planner:"]
    for planner in dict.fromkeys(run.planner for run in runs):
        lines += _shared(planner, {r.scenario: _planner_config(r)
                                   for r in runs if r.planner == planner})
    drivers = dict.fromkeys(_text(run.data.info.get("controller")) for run in runs)
    lines += ["", f"Driver (controller): {', '.join(drivers)}"]
    versions: dict[str, str] = {}
    for run in runs:
        versions.update({k: str(v) for k, v in (run.data.info.get("versions") or {}).items()})
    lines += ["", "Package versions: " + (", ".join(f"{k} {v}" for k, v in sorted(versions.items()))
                                        or "not recorded")]
    lines += ["", "The full resolved configuration of each run is in run.json in its run folder: "
              + ", ".join(relative_run_folders(runs)) + "."]
    if notes:
        lines += ["", "Notes:", *(f"  {note}" for note in notes)]
    wrapped: list[str] = []
    for line in lines:
        indent = " " * (len(line) - len(line.lstrip()) + 4)
        wrapped += textwrap.wrap(line, _WRAP, subsequent_indent=indent) or [""]
    return wrapped


def _chunks(items: list, size: int) -> list[list]:
    return [items[k:k + size] for k in range(0, len(items), size)] or [[]]


def _page(title: str) -> tuple[Figure, Any]:
    fig, (ax,) = new_figure(PAGE_SIZE)
    ax.axis("off")
    ax.set_title(title, loc="left", fontsize="large")
    return fig, ax


def _monospace(ax: Any, lines: list[str], top: float = 1.0) -> None:
    ax.text(0.0, top, "\n".join(lines), family="monospace", fontsize=7.5, va="top",
            transform=ax.transAxes)


def text_pages(title: str, lines: list[str]) -> list[Figure]:
    """Pages of monospaced text, :data:`LINES_PER_PAGE` lines each."""
    pages = []
    for chunk in _chunks(lines, LINES_PER_PAGE):
        fig, ax = _page(title)
        _monospace(ax, chunk)
        pages.append(fig)
    return pages


def summary_pages(groups: list[ScenarioGroup], notes: list[str]) -> list[Figure]:
    """The summary page: the run table above the key configuration; text that does not fit
    below the table continues on further text pages."""
    rows, lines = run_table(groups), summary_lines(groups, notes)
    fig, ax = _page("Planner comparison: summary")
    height = 0.025 * (len(rows) + 1)
    table = ax.table(cellText=rows, colLabels=RUN_COLUMNS, cellLoc="left",
                     bbox=(0.0, 1.0 - height, 1.0, height))
    table.auto_set_font_size(False)
    table.set_fontsize(6.5)
    table.auto_set_column_width(list(range(len(RUN_COLUMNS))))
    top = 0.97 - height
    fits = max(0, int(top * LINES_PER_PAGE))
    _monospace(ax, lines[:fits], top=top)
    rest = lines[fits:]
    return [fig, *(text_pages("Planner comparison: summary (continued)", rest) if rest else [])]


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
    pages = [*summary_pages(groups, notes), *figures, *table_pages(rows)]
    with PdfPages(path) as pdf:
        for page in pages:
            pdf.savefig(page)
    return path
