"""Shared figure machinery: headless figures, saving, planner styles, the overlay of planners
and vehicle footprints.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas directly (no
pyplot, no global state), so reports render headless and in any thread.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from reports.runs import ReportRun

DPI = 150
"""Resolution of every PNG [dots per inch]; a figure of size (w, h) inches is w*DPI x h*DPI."""


@dataclass(frozen=True)
class PlannerStyle:
    """How one planner is drawn and named in the legends."""

    label: str
    color: str


PLANNER_STYLES: dict[str, PlannerStyle] = {
    "proposed": PlannerStyle("Proposed (Dijkstra + corridor + MPC)", "tab:blue"),
    "baseline": PlannerStyle("Previous study (DP + piecewise-jerk QP)", "tab:orange"),
}
_OTHER_COLORS = ("tab:green", "tab:purple", "tab:brown", "tab:pink")


def planner_style(planner: str) -> PlannerStyle:
    """Style of ``planner``; planners without a fixed style get a stable colour of their own."""
    if planner in PLANNER_STYLES:
        return PLANNER_STYLES[planner]
    color = _OTHER_COLORS[sum(planner.encode()) % len(_OTHER_COLORS)]
    return PlannerStyle(planner, color)


def new_figure(size: tuple[float, float], nrows: int = 1, ncols: int = 1,
               sharex: bool = False) -> tuple[Figure, list[Axes]]:
    """A headless figure of ``size`` inches with a grid of axes (flattened, row-major)."""
    fig = Figure(figsize=size, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    return fig, list(axes.ravel())


def save_png(fig: Figure, path: Path) -> Path:
    """Save ``fig`` as PNG at :data:`DPI` keeping its exact size (no tight bounding box)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, format="png")
    return path


def overlay(ax: Axes, runs: tuple[ReportRun, ...], column: str, x: str = "t",
            ylabel: str = "", xlabel: str = "Time [s]") -> None:
    """Draw ``column`` against ``x`` from each run's timeseries.csv, one labelled line per
    planner: the one "both planners overlaid" plot every time-series figure uses."""
    for run in runs:
        style = planner_style(run.planner)
        series = run.data.timeseries
        ax.plot(series[x], series[column], color=style.color, lw=1.2, label=style.label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def rectangle_corners(cx: float, cy: float, heading: float, length: float,
                      width: float) -> np.ndarray:
    """Corners (4 x 2) of a ``length`` x ``width`` rectangle centred on (cx, cy), rotated by
    ``heading`` [rad] counter-clockwise."""
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float) * [length / 2, width / 2]
    c, s = np.cos(heading), np.sin(heading)
    rotation = np.array([[c, -s], [s, c]])
    return half @ rotation.T + [cx, cy]


def add_footprint(ax: Axes, cx: float, cy: float, heading: float, length: float,
                  width: float, color: str, label: str | None = None,
                  alpha: float = 0.5) -> Polygon:
    """Draw a vehicle footprint to scale and return the patch."""
    patch = Polygon(rectangle_corners(cx, cy, heading, length, width), closed=True,
                    facecolor=color, edgecolor="black", lw=0.6, alpha=alpha, label=label)
    ax.add_patch(patch)
    return patch


def headings(t: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Direction of travel atan2(dy/dt, dx/dt) of a sampled trace (0 for a single sample)."""
    if len(t) < 2:
        return np.zeros(len(t))
    return np.arctan2(np.gradient(y, t), np.gradient(x, t))
