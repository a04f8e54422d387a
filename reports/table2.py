"""The paper's Table 2: our run.json metrics beside the published values, as CSV and Markdown.

Every number in the "ours" column is copied unchanged from the run.json metric named in the
row's ``metric`` field; the "paper" column comes from :mod:`reports.paper_values`.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from reports.paper_values import paper_value
from reports.runs import ScenarioGroup


@dataclass(frozen=True)
class Feature:
    """One quantity of Table 2 and the run.json metrics that hold it."""

    title: str
    unit: str
    statistics: tuple[tuple[str, str], ...]  # (statistic, run.json metric)


FEATURES: tuple[Feature, ...] = (
    Feature("Lateral acceleration", "m/s²", (("max", "lat_acc_max"), ("min", "lat_acc_min"))),
    Feature("Lateral jerk", "m/s³", (("max", "jerk_max"), ("min", "jerk_min"))),
    Feature("Curvature", "1/m", (("max", "curvature_max"), ("min", "curvature_min"))),
    Feature("Steering-wheel angle", "rad",
            (("max", "steering_angle_max"), ("min", "steering_angle_min"))),
    Feature("Computing time per planning cycle", "s", (("mean", "plan_time_mean_s"),)),
    Feature("Total planning time", "s", (("total", "plan_time_total_s"),)),
)

CSV_COLUMNS = ("feature", "scenario", "planner", "statistic", "metric", "unit", "ours", "paper",
               "paper_source")


@dataclass(frozen=True)
class Table2Row:
    """One number of ours (run.json ``metric``) and the paper's counterpart, if published."""

    feature: str
    scenario: str
    planner: str
    statistic: str
    metric: str
    unit: str
    ours: float
    paper: float | None
    paper_source: str


def table2_rows(groups: list[ScenarioGroup]) -> list[Table2Row]:
    """Rows ordered as the paper's table: feature, then scenario, then planner."""
    rows = []
    for feature in FEATURES:
        for group in groups:
            for run in group.runs:
                for statistic, metric in feature.statistics:
                    published = paper_value(group.scenario, run.planner, metric)
                    rows.append(Table2Row(
                        feature=feature.title, scenario=group.scenario, planner=run.planner,
                        statistic=statistic, metric=metric, unit=feature.unit,
                        ours=float(run.metrics[metric]),
                        paper=None if published is None else published.value,
                        paper_source="" if published is None else published.source,
                    ))
    return rows


def write_table2_csv(rows: list[Table2Row], path: Path) -> Path:
    """One row per number, floats written exactly (``repr``), empty where the paper is silent."""
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS)
        for row in rows:
            writer.writerow([row.feature, row.scenario, row.planner, row.statistic, row.metric,
                             row.unit, repr(row.ours),
                             "" if row.paper is None else repr(row.paper), row.paper_source])
    return path


def format_number(value: float | None) -> str:
    """Four significant digits, "—" for unpublished, "nan" kept visible."""
    if value is None:
        return "—"
    if math.isnan(value):
        return "nan"
    return f"{value:.4g}"


def table2_grid(rows: list[Table2Row]) -> tuple[list[str], list[list[str]]]:
    """Header and cells of the side-by-side table: one line per feature, scenario and planner
    with ours and the paper's value for each statistic (max/min, or mean/total)."""
    header = ["Feature", "Scenario", "Planner", "Statistic", "Ours", "Paper", "Unit"]
    cells = [[r.feature, r.scenario, r.planner, r.statistic, format_number(r.ours),
              format_number(r.paper), r.unit] for r in rows]
    return header, cells


def table2_markdown(rows: list[Table2Row]) -> str:
    """The table as GitHub Markdown, with the paper's sources listed below it."""
    header, cells = table2_grid(rows)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(line) + " |" for line in cells]
    sources = sorted({r.paper_source for r in rows if r.paper_source})
    lines += ["", "Paper values: " + "; ".join(sources) + "." if sources
              else "No published values for these scenarios."]
    return "\n".join(lines) + "\n"


def write_table2(rows: list[Table2Row], out_dir: Path) -> tuple[Path, Path]:
    """Write ``table2.csv`` and ``table2.md`` into ``out_dir``; returns both paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    md_path = out_dir / "table2.md"
    md_path.write_text(table2_markdown(rows))
    return write_table2_csv(rows, out_dir / "table2.csv"), md_path
