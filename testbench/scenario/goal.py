"""A goal region (e.g. a CommonRoad planning problem's goal): where the run may end early.

The goal is reached when the ego (its centre of gravity) satisfies every condition of one of
the :class:`GoalState` alternatives at the same instant: time within ``[t_min, t_max]``,
and, where given, the position inside one of the polygons, the speed within its interval and
the heading within its interval (modulo 2 pi).

:func:`goal_region` is the goal as the planners see it (``PlanningInput.goal``): the Frenet
box of the polygons on the road's reference line and the time window relative to now.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from planner.records import GoalRegion
from testbench.scenario.road import Road


def inside_polygon(x: float, y: float, vertices: tuple[tuple[float, float], ...]) -> bool:
    """Even-odd rule: True when (x, y) is inside the closed polygon ``vertices``."""
    v = np.asarray(vertices, dtype=float)
    x0, y0 = v[:, 0], v[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return bool(np.count_nonzero(crosses & (x < x_at)) % 2)


@dataclass(frozen=True)
class GoalState:
    """One alternative of a goal: a time window [s] and optional position polygons [m],
    speed interval [m/s] and heading interval [rad]."""

    t_min: float
    t_max: float
    polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    speed: tuple[float, float] | None = None
    heading: tuple[float, float] | None = None

    def reached(self, t: float, x: float, y: float, yaw: float, speed: float) -> bool:
        """True when the state (t, x, y, yaw, speed) meets every condition."""
        if not self.t_min - 1e-9 <= t <= self.t_max + 1e-9:
            return False
        if self.polygons and not any(inside_polygon(x, y, p) for p in self.polygons):
            return False
        if self.speed is not None and not self.speed[0] <= speed <= self.speed[1]:
            return False
        if self.heading is not None:
            lo, hi = self.heading
            return (yaw - lo) % (2.0 * math.pi) <= (hi - lo) % (2.0 * math.pi) or hi - lo >= (
                2.0 * math.pi)
        return True


@dataclass(frozen=True)
class Goal:
    """Alternatives; reached when any one is."""

    states: tuple[GoalState, ...]

    def reached(self, t: float, x: float, y: float, yaw: float, speed: float) -> bool:
        """True when one alternative is reached by the state (t, x, y, yaw, speed)."""
        return any(g.reached(t, x, y, yaw, speed) for g in self.states)


@functools.lru_cache(maxsize=32)
def frenet_box(state: GoalState, road: Road) -> tuple[float, float, float, float]:
    """(s_min, s_max, l_min, l_max) [m] of the vertices of ``state``'s polygons in ``road``'s
    Frenet frame (computed once per state and road: the loop asks every planning cycle)."""
    points = np.concatenate([np.asarray(p, dtype=float) for p in state.polygons])
    s, l = road.to_frenet(points[:, 0], points[:, 1])
    return float(s.min()), float(s.max()), float(l.min()), float(l.max())


def goal_region(goal: Goal | None, road: Road, t: float) -> GoalRegion | None:
    """The goal as a planner sees it at time ``t`` [s]: the first alternative with a position
    whose time window has not closed, as the Frenet box of its polygons (:func:`frenet_box`)
    and its window relative to ``t``; None without a goal or without such an alternative."""
    if goal is None:
        return None
    state = next((g for g in goal.states if g.polygons and g.t_max >= t), None)
    if state is None:
        return None
    s_min, s_max, l_min, l_max = frenet_box(state, road)
    return GoalRegion(s_min, s_max, l_min, l_max, state.t_min - t, state.t_max - t)
