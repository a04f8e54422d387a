"""The refined path as a path: l, l' and l'' of each planner's refined path at the instants of
the Fig. 2 snapshots, both planners overlaid.

One row of three panels per instant (the planning cycle of each run nearest to it), against
the distance ahead of that cycle's ego station. Markers are the planner's stations, where
``plans.npz`` holds the values (``path_l``, ``path_dl``, ``path_ddl``); a path whose l''
flips sign from station to station rings. Run folders written before l' and l'' were stored
are left out of the figure.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from reports.figures import new_figure, planner_style
from reports.runs import ReportRun, ScenarioGroup, nearest_index
from reports.snapshot import default_instants

ROW_SIZE = (10.0, 2.4)
"""Width and height [in] of one row (one instant); a figure of n instants is 10 x 2.4 n."""

COLUMNS = (("path_l", "l [m]"), ("path_dl", "l' [-]"), ("path_ddl", "l'' [1/m]"))


def profile_figsize(count: int) -> tuple[float, float]:
    """Figure size [in] of a profile figure with ``count`` instants."""
    return ROW_SIZE[0], ROW_SIZE[1] * count


def has_derivatives(run: ReportRun) -> bool:
    """True when every cycle of the run's plans.npz holds l' and l'' at each station."""
    plans = run.data.plans
    return bool(plans) and all(
        p.path_dl.size == p.path_s.size and p.path_ddl.size == p.path_s.size for p in plans)


def profile_instants(group: ScenarioGroup, instants: list[float] | None) -> list[float]:
    """``instants``, or the default snapshot instants of the group's first run with plans."""
    if instants is not None:
        return instants
    first = next(run for run in group.runs if run.data.plans)
    return default_instants(first.data.plans)


def path_profile_figure(group: ScenarioGroup, instants: list[float] | None = None
                        ) -> Figure | None:
    """l, l', l'' of the refined paths of ``group``'s runs at ``instants`` [s] (default: the
    first run's snapshot instants); None when no run holds l' and l''."""
    runs = [run for run in group.runs if has_derivatives(run)]
    if not runs:
        return None
    chosen = profile_instants(group, instants)
    fig, axes = new_figure(profile_figsize(len(chosen)), nrows=len(chosen), ncols=len(COLUMNS))
    for row, when in enumerate(chosen):
        panels = axes[row * len(COLUMNS):(row + 1) * len(COLUMNS)]
        cycles = []
        for run in runs:
            plans = run.data.plans
            snap = plans[nearest_index(np.array([p.t for p in plans]), when)]
            cycles.append(f"{snap.t:.2f}")
            style = planner_style(run.planner)
            for col, (ax, (field, _)) in enumerate(zip(panels, COLUMNS, strict=True)):
                ax.plot(snap.path_s - snap.ego_s, getattr(snap, field), color=style.color,
                        marker=".", ms=3, lw=1.0,
                        label=style.label if row == col == 0 else None)
        for ax, (_, label) in zip(panels, COLUMNS, strict=True):
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            ax.axhline(0.0, color="0.6", lw=0.6)
        panels[0].set_title(f"planning cycle at t = {' / '.join(cycles)} s", fontsize="small",
                            loc="left")
    for ax in axes[-len(COLUMNS):]:
        ax.set_xlabel("distance ahead of the ego [m]")
    fig.legend(loc="outside lower center", ncols=len(runs), fontsize="small")
    fig.suptitle(f"{group.title}: refined path l, l', l'' at the snapshot instants")
    return fig
