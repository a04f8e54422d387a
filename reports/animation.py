"""An animation of one run, like the paper's video: a view that follows the ego, with the ego
and targets as rectangles to scale and the current refined path.

The view is drawn on the straightened road (Frenet s-l), where the run folder holds the refined
path exactly as planned; on a straight road this is the bird's-eye view itself. Headings are the
direction of travel in that frame. GIF is written with Pillow; MP4 as well when ffmpeg exists.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import animation
from matplotlib.patches import Polygon

from reports.figures import add_footprint, headings, new_figure, planner_style, rectangle_corners
from reports.runs import ReportRun, nearest_index, target_traces

ANIMATION_SIZE = (8.0, 3.0)
ANIMATION_DPI = 80
VIEW_BEHIND_M = 30.0
VIEW_AHEAD_M = 120.0


@dataclass(frozen=True, eq=False)
class _Mover:
    """A vehicle's sampled trace on the s-l plane and its patch in the animation."""

    t: np.ndarray
    s: np.ndarray
    l: np.ndarray
    heading: np.ndarray
    length: float
    width: float
    patch: Polygon

    def move_to(self, when: float) -> None:
        i = nearest_index(self.t, when)
        self.patch.set_xy(rectangle_corners(self.s[i], self.l[i], self.heading[i],
                                            self.length, self.width))


def frame_indices(samples: int, max_frames: int) -> np.ndarray:
    """Indices of at most ``max_frames`` evenly spread rows out of ``samples``."""
    if max_frames < 1:
        raise ValueError(f"max_frames is {max_frames}; expected at least 1")
    return np.unique(np.linspace(0, samples - 1, min(samples, max_frames)).round().astype(int))


def animate_run(run: ReportRun, out_stem: Path, max_frames: int = 100,
                fps: int = 10) -> list[Path]:
    """Render ``run`` to ``out_stem``.gif (and ``out_stem``.mp4 when ffmpeg is available).

    Rows of timeseries.csv are subsampled to at most ``max_frames`` frames. Returns the files
    written.
    """
    series = run.data.timeseries
    t, s, l = series["t"], series["s"], series["l"]
    fig, (ax,) = new_figure(ANIMATION_SIZE)
    style = planner_style(run.planner)
    length, width = run.ego_size
    movers = [_Mover(t, s, l, headings(t, s, l), length, width,
                     add_footprint(ax, s[0], l[0], 0.0, length, width, "tab:green", "ego",
                                   alpha=0.8))]
    for k, trace in enumerate(target_traces(run.data.targets).values()):
        patch = add_footprint(ax, trace["s"][0], trace["l"][0], 0.0, trace["length"][0],
                              trace["width"][0], "0.4", "targets" if k == 0 else None)
        movers.append(_Mover(trace["t"], trace["s"], trace["l"],
                             headings(trace["t"], trace["s"], trace["l"]),
                             float(trace["length"][0]), float(trace["width"][0]), patch))
    (trail,) = ax.plot([], [], color="tab:green", lw=0.8, label="ego trace")
    (path_line,) = ax.plot([], [], color=style.color, lw=1.6, label="refined path")
    plans = run.data.plans
    plan_t = np.array([p.t for p in plans])
    all_l = np.concatenate([l, *(m.l for m in movers), *(p.path_l for p in plans)])
    ax.set_ylim(all_l.min() - 2.5, all_l.max() + 2.5)
    ax.set_xlabel("s [m]")
    ax.set_ylabel("l [m]")
    ax.legend(loc="upper right", fontsize="x-small", ncols=4)
    title = ax.set_title(" ")
    fig.get_layout_engine().execute(fig)
    fig.set_layout_engine("none")  # lay out once: re-running it on every frame is the bulk

    def update(i: int) -> None:
        when = float(t[i])
        for mover in movers:
            mover.move_to(when)
        trail.set_data(s[: i + 1], l[: i + 1])
        current = np.searchsorted(plan_t, when, side="right") - 1
        if current >= 0:
            path_line.set_data(plans[current].path_s, plans[current].path_l)
        ax.set_xlim(s[i] - VIEW_BEHIND_M, s[i] + VIEW_AHEAD_M)
        title.set_text(f"{run.scenario}, {style.label}: t = {when:.1f} s")

    out_stem.parent.mkdir(parents=True, exist_ok=True)
    writers: list[tuple[animation.AbstractMovieWriter, Path]] = [
        (animation.PillowWriter(fps=fps), out_stem.with_suffix(".gif"))
    ]
    if animation.writers.is_available("ffmpeg"):
        writers.append((animation.FFMpegWriter(fps=fps), out_stem.with_suffix(".mp4")))
    for writer, path in writers:
        with writer.saving(fig, path, ANIMATION_DPI):
            for i in frame_indices(len(t), max_frames):
                update(int(i))
                writer.grab_frame()
    return [path for _, path in writers]
