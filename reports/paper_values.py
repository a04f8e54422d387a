"""The paper's published results, to set beside ours.

Source: the paper's section "Simulation and results": Table 2 ("Comparison between Proposed
Algorithm and Previous Study", IPG CarMaker + MATLAB) for scenarios 1 and 2, and the text of
subsection "Scenario 3: Straight road - multiple target vehicles" for scenario 3 (proposed
planner only; the paper gives no baseline or timing for scenario 3).

Planner names follow run.json: ``proposed`` (Dijkstra + corridor + MPC) and ``baseline``
(the "previous study": sampled points + polynomials + QP). Metric names are run.json's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

_TABLE2 = "Table 2"
_TABLE2_TIME = "Table 2, 'Average computation time per step' (one value for scenarios 1 and 2)"
_TEXT3 = "Scenario 3 text ('the lateral acceleration is bounded between ...')"


@dataclass(frozen=True)
class PaperValue:
    """One published number and where in the paper it is printed."""

    value: float
    source: str


def _entries(source: str, **metrics: float) -> dict[str, PaperValue]:
    return {name: PaperValue(value, source) for name, value in metrics.items()}


def _extremes(
    source: str,
    lat_acc: tuple[float, float],
    jerk: tuple[float, float],
    curvature: tuple[float, float],
    steering_angle: tuple[float, float],
) -> dict[str, PaperValue]:
    """Entries for the (max, min) pairs of the four signal features of Table 2."""
    pairs = {"lat_acc": lat_acc, "jerk": jerk, "curvature": curvature,
             "steering_angle": steering_angle}
    out: dict[str, PaperValue] = {}
    for feature, (hi, lo) in pairs.items():
        out[f"{feature}_max"] = PaperValue(hi, source)
        out[f"{feature}_min"] = PaperValue(lo, source)
    return out


PAPER_VALUES: dict[tuple[str, str], dict[str, PaperValue]] = {
    ("scenario1", "proposed"): {
        **_extremes(_TABLE2, (1.028, -1.545), (0.033, -0.021), (0.016, -0.029), (0.072, -0.130)),
        **_entries(_TABLE2_TIME, plan_time_mean_s=0.0017),
        **_entries(_TABLE2, plan_time_total_s=34.847),
    },
    ("scenario1", "baseline"): {
        **_extremes(_TABLE2, (4.140, -3.966), (0.103, -0.077), (0.087, -0.080), (0.378, -0.346)),
        **_entries(_TABLE2_TIME, plan_time_mean_s=0.0021),
        **_entries(_TABLE2, plan_time_total_s=48.452),
    },
    ("scenario2", "proposed"): {
        **_extremes(_TABLE2, (-0.210, -3.491), (0.034, -0.046), (-0.003, -0.080),
                    (-0.014, -0.349)),
        **_entries(_TABLE2_TIME, plan_time_mean_s=0.0017),
        **_entries(_TABLE2, plan_time_total_s=18.213),
    },
    ("scenario2", "baseline"): {
        **_extremes(_TABLE2, (1.666, -4.322), (0.070, -0.051), (0.038, -0.096), (0.17, -0.407)),
        **_entries(_TABLE2_TIME, plan_time_mean_s=0.0021),
        **_entries(_TABLE2, plan_time_total_s=25.843),
    },
    ("scenario3", "proposed"): _extremes(
        _TEXT3, (0.341, -0.812), (0.008, -0.013), (0.013, -0.028), (0.06, -0.128)
    ),
}

PAPER_FIGURES: dict[str, dict[str, int]] = {
    "scenario1": {"lateral": 4, "curvature": 3},
    "scenario2": {"lateral": 6, "curvature": 5},
    "scenario3": {"lateral": 15, "curvature": 16, "birdseye": 14},
}
"""Number of the paper's figure showing the same quantity for each shipped scenario."""


def paper_scenario_key(scenario: str) -> str:
    """The shipped-scenario key of a run.json ``scenario`` (a name or a TOML path)."""
    return Path(scenario).stem.lower()


def paper_value(scenario: str, planner: str, metric: str) -> PaperValue | None:
    """The paper's value of ``metric`` for ``scenario`` and ``planner``, or None if unpublished."""
    return PAPER_VALUES.get((paper_scenario_key(scenario), planner), {}).get(metric)


def paper_figure(scenario: str, quantity: str) -> int | None:
    """Number of the paper's figure for ``quantity`` in ``scenario``, or None."""
    return PAPER_FIGURES.get(paper_scenario_key(scenario), {}).get(quantity)
