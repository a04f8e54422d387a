"""Table 2: every number is the run.json metric it names; paper values from the paper."""

from __future__ import annotations

import csv
import json

import pytest

from reports.paper_values import PAPER_VALUES, paper_scenario_key, paper_value
from reports.table2 import ALL_FEATURES, EXTRA_FEATURES, format_number, ours_header

# with pytest-xdist, on one worker: these modules share the built report (session fixture)
pytestmark = pytest.mark.xdist_group("reports")


def _metrics(built):
    """run.json metrics by (scenario, planner, controller)."""
    out = {}
    for run_dir in built.run_dirs:
        info = json.loads((run_dir / "run.json").read_text())
        out[(info["scenario"], info["planner"], info["controller"])] = info["metrics"]
    return out


def _csv_rows(built):
    with (built.out_dir / "table2.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_csv_numbers_equal_run_json_metrics_exactly(built):
    metrics = _metrics(built)
    rows = _csv_rows(built)
    per_run = sum(len(f.statistics) for f in ALL_FEATURES)
    assert len(rows) == per_run * len(metrics)
    blanks = 0
    for row in rows:
        value = metrics[(row["scenario"], row["planner"], row["controller"])].get(row["metric"])
        if value is None:  # null in run.json, or a run folder from before the metric
            assert row["ours"] == ""
            blanks += 1
        else:
            assert float(row["ours"]) == value
    # the legacy run lacks every extra metric; baseline + pure pursuit has null TTC and THW
    legacy = sum(len(f.statistics) for f in EXTRA_FEATURES)
    assert blanks == legacy + 2


def test_every_metric_of_every_run_appears_once(built):
    seen = [(r["scenario"], r["planner"], r["controller"], r["metric"])
            for r in _csv_rows(built)]
    expected = [(*key, m) for key in _metrics(built)
                for f in ALL_FEATURES for _, m in f.statistics]
    assert sorted(seen) == sorted(expected)


def test_paper_column_is_the_published_value(built):
    for row in _csv_rows(built):
        published = paper_value(row["scenario"], row["planner"], row["metric"])
        if published is None:
            assert row["paper"] == "" and row["paper_source"] == ""
        else:
            assert float(row["paper"]) == published.value
            assert row["paper_source"] == published.source


def test_markdown_shows_the_drivers_side_by_side(built):
    metrics = _metrics(built)
    lines = (built.out_dir / "table2.md").read_text().splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    drivers = ["pure-pursuit", "stanley"]
    assert header == ["Feature", "Scenario", "Planner", "Statistic",
                      *(ours_header(d) for d in drivers), "Paper", "Unit"]
    body = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]
            if line.startswith("| ")]
    # one line per number of a (scenario, planner), the drivers' values next to each other
    assert len(body) == len({(r["feature"], r["scenario"], r["planner"], r["statistic"])
                             for r in _csv_rows(built)})
    for feature, scenario, planner, statistic, *ours, paper, unit in body:
        spec = next(f for f in ALL_FEATURES if f.title == feature)
        metric = dict(spec.statistics)[statistic]
        assert unit == spec.unit
        for driver, cell in zip(drivers, ours, strict=True):
            run = metrics.get((scenario, planner, driver))
            assert cell == ("" if run is None else format_number(run.get(metric)))
        published = paper_value(scenario, planner, metric)
        assert paper == format_number(None if published is None else published.value)


def test_paper_values_match_table2_and_scenario3_text():
    # Spot checks against the paper: Table 2 rows and the scenario 3 paragraph.
    assert PAPER_VALUES[("scenario1", "proposed")]["lat_acc_max"].value == 1.028
    assert PAPER_VALUES[("scenario1", "baseline")]["steering_angle_min"].value == -0.346
    assert PAPER_VALUES[("scenario2", "proposed")]["curvature_min"].value == -0.080
    assert PAPER_VALUES[("scenario2", "baseline")]["plan_time_total_s"].value == 25.843
    assert PAPER_VALUES[("scenario3", "proposed")]["jerk_min"].value == -0.013
    assert ("scenario3", "baseline") not in PAPER_VALUES
    for values in PAPER_VALUES.values():
        for feature in ("lat_acc", "jerk", "curvature", "steering_angle"):
            assert values[f"{feature}_max"].value >= values[f"{feature}_min"].value
    # Paper's reported reductions in total planning time: 28.08 % and 29.52 %.
    for scenario, reduction in (("scenario1", 28.08), ("scenario2", 29.52)):
        ours = PAPER_VALUES[(scenario, "proposed")]["plan_time_total_s"].value
        theirs = PAPER_VALUES[(scenario, "baseline")]["plan_time_total_s"].value
        assert abs(100 * (1 - ours / theirs) - reduction) < 0.01


def test_scenario_key_accepts_names_and_toml_paths():
    assert paper_scenario_key("scenario2") == "scenario2"
    assert paper_scenario_key("some/dir/Scenario2.toml") == "scenario2"
    assert paper_value("some/dir/scenario1.toml", "baseline", "lat_acc_max").value == 4.140
    assert paper_value("my_road", "proposed", "lat_acc_max") is None


def test_format_number():
    assert format_number(None) == "—"
    assert format_number(float("nan")) == "nan"
    assert format_number(0.0017166) == "0.001717"
    assert format_number(-3.4914) == "-3.491"
