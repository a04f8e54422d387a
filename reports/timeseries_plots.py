"""Per-scenario figures with both planners overlaid: the paper's Figs. 3-6 and 14-16, the
bird's-eye view of the runs and the distribution of computing time per planning cycle."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from reports.figures import add_footprint, new_figure, overlay, planner_style
from reports.paper_values import paper_figure
from reports.runs import ScenarioGroup, nearest_index, target_traces

SIGNAL_FIGSIZE = (8.0, 6.0)
BIRDSEYE_FIGSIZE = (10.0, 4.5)
COMPUTE_FIGSIZE = (9.0, 4.0)
STAGES = ("grid", "search", "corridor", "mpc")
"""Stage columns of plan_times.csv, stacked in the computing-time figure."""

_TARGET_COLOR = "0.45"
_STRETCH_RATIO = 0.1  # below this y-extent / x-extent the bird's-eye lateral axis is stretched


@dataclass(frozen=True)
class NamedFigure:
    """A figure and the file stem it is saved under."""

    name: str
    figure: Figure


@dataclass(frozen=True)
class SignalPair:
    """Two timeseries.csv columns drawn one above the other, as in the paper's figures."""

    name: str
    title: str
    quantity: str  # key into reports.paper_values.PAPER_FIGURES
    columns: tuple[tuple[str, str], tuple[str, str]]  # (column, axis label) top and bottom


LATERAL = SignalPair(
    "lat_acc_jerk", "Lateral acceleration and jerk", "lateral",
    (("ay", "Lateral acceleration [m/s²]"), ("jerk_y", "Lateral jerk [m/s³]")),
)
CURVATURE = SignalPair(
    "curvature_steering", "Curvature and steering-wheel angle", "curvature",
    (("curvature", "Curvature [1/m]"), ("steering_wheel_angle", "Steering-wheel angle [rad]")),
)


def _title(group: ScenarioGroup, text: str, quantity: str) -> str:
    number = paper_figure(group.scenario, quantity)
    return f"{group.title}: {text}" + (f" (cf. paper Fig. {number})" if number else "")


def signal_figure(group: ScenarioGroup, pair: SignalPair) -> Figure:
    """Two stacked panels of ``pair``'s columns against time, both planners overlaid."""
    fig, axes = new_figure(SIGNAL_FIGSIZE, nrows=2, sharex=True)
    for ax, (column, label) in zip(axes, pair.columns, strict=True):
        overlay(ax, group.runs, column, ylabel=label)
    axes[0].set_xlabel("")
    fig.suptitle(_title(group, pair.title, pair.quantity))
    return fig


def _footprint_times(group: ScenarioGroup, count: int) -> np.ndarray:
    t_start = max(float(r.data.timeseries["t"][0]) for r in group.runs)
    t_end = min(float(r.data.timeseries["t"][-1]) for r in group.runs)
    return np.linspace(t_start, t_end, count + 2)[1:-1]


def _draw_targets(ax: Axes, group: ScenarioGroup, times: np.ndarray) -> None:
    """Target traces and footprints from the first run (targets follow the scenario script)."""
    traces = target_traces(group.runs[0].data.targets)
    for k, (target, trace) in enumerate(traces.items()):
        ax.plot(trace["x"], trace["y"], color=_TARGET_COLOR, lw=0.8, ls="--",
                label="targets" if k == 0 else None)
        for when in times:
            i = nearest_index(trace["t"], when)
            add_footprint(ax, trace["x"][i], trace["y"][i], trace["yaw"][i],
                          trace["length"][i], trace["width"][i], _TARGET_COLOR)
        ax.annotate(target, (trace["x"][0], trace["y"][0]), fontsize="x-small")


def birdseye_figure(group: ScenarioGroup, footprints: int = 4) -> Figure:
    """Bird's-eye view (x, y) of each planner's ego trajectory with the targets' traces and
    footprints drawn to scale at ``footprints`` common instants.

    The axes are equal when the trajectory is not too flat; otherwise the lateral axis is
    stretched and says so.
    """
    fig, (ax,) = new_figure(BIRDSEYE_FIGSIZE)
    overlay(ax, group.runs, "y", x="x", ylabel="y [m]", xlabel="x [m]")
    times = _footprint_times(group, footprints)
    for run in group.runs:
        series = run.data.timeseries
        length, width = run.ego_size
        for when in times:
            i = nearest_index(series["t"], when)
            add_footprint(ax, series["x"][i], series["y"][i], series["yaw"][i], length, width,
                          planner_style(run.planner).color)
    _draw_targets(ax, group, times)
    xs = np.concatenate([r.data.timeseries["x"] for r in group.runs])
    ys = np.concatenate([r.data.timeseries["y"] for r in group.runs])
    x_extent, y_extent = np.ptp(xs), np.ptp(ys)
    if y_extent >= _STRETCH_RATIO * x_extent:
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax.set_ylabel("y [m] (lateral axis stretched, not to scale)")
    ax.legend(loc="best", fontsize="small")
    stamps = ", ".join(f"{t:.1f}" for t in times)
    ax.set_title(_title(group, f"bird's-eye view, footprints at t = {stamps} s", "birdseye"))
    return fig


def compute_time_figure(group: ScenarioGroup) -> Figure | None:
    """Computing time per planning cycle from plan_times.csv: box plot of the total per
    planner (mean marked) and the mean time of each stage; None if no run has the file."""
    timed = [(r, r.plan_times) for r in group.runs if r.plan_times is not None]
    if not timed:
        return None
    fig, (box_ax, stage_ax) = new_figure(COMPUTE_FIGSIZE, ncols=2)
    labels = [planner_style(run.planner).label for run, _ in timed]
    colors = [planner_style(run.planner).color for run, _ in timed]
    parts = box_ax.boxplot([1e3 * times["total"] for _, times in timed], tick_labels=labels,
                           showmeans=True, patch_artist=True)
    for patch, color in zip(parts["boxes"], colors, strict=True):
        patch.set_facecolor(color)
        patch.set_alpha(0.5)
    box_ax.set_ylabel("Computing time per planning cycle [ms]")
    box_ax.tick_params(axis="x", labelsize="x-small")
    box_ax.grid(True, axis="y", alpha=0.3)
    bottom = np.zeros(len(timed))
    for stage in STAGES:
        means = np.array([1e3 * np.mean(times[stage]) for _, times in timed])
        stage_ax.bar(range(len(timed)), means, bottom=bottom, label=stage)
        bottom += means
    stage_ax.set_xticks(range(len(timed)), labels, fontsize="x-small")
    stage_ax.set_ylabel("Mean time per cycle by stage [ms]")
    stage_ax.legend(fontsize="small")
    fig.suptitle(f"{group.title}: computing time per planning cycle")
    return fig


def scenario_figures(group: ScenarioGroup) -> tuple[list[NamedFigure], list[str]]:
    """Every overlaid figure of ``group`` and notes on figures that had to be skipped."""
    figures = [
        NamedFigure(LATERAL.name, signal_figure(group, LATERAL)),
        NamedFigure(CURVATURE.name, signal_figure(group, CURVATURE)),
        NamedFigure("birdseye", birdseye_figure(group)),
    ]
    notes = []
    compute = compute_time_figure(group)
    if compute is None:
        notes.append(f"{group.title}: no plan_times.csv in any run folder; "
                     "computing-time figure skipped")
    else:
        figures.append(NamedFigure("compute_time", compute))
    untimed = [str(r.data.path) for r in group.runs if r.plan_times is None]
    if compute is not None and untimed:
        notes.append(f"{group.title}: no plan_times.csv in {', '.join(untimed)}; "
                     "left out of the computing-time figure")
    return figures, notes
