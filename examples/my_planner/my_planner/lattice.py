"""A quintic lane-change lattice with a collision check.

Each cycle the planner builds one candidate per (lane centre, manoeuvre time): a quintic
``l(u)``, ``u = s - s_ego``, from the ego's ``(l, l', l'')`` to ``(l_lane, 0, 0)`` over
``L = max(min_length, T * v)`` metres, then straight on the lane centre (Werling et al. 2010,
"Optimal trajectory generation for dynamic street scenarios in a Frenet frame", lateral
quintics). A candidate is rejected when the ego's footprint leaves the road edges, or when, at
the time the ego reaches a station (constant speed), it overlaps a target's predicted box
grown by the lateral and longitudinal margins. Targets entirely behind the ego in its own lane
are followers and are ignored. The cheapest clear candidate wins:

    cost = w_jerk * ∫ j² dt + w_time * T + w_lane * |l_lane - l_reference| + w_change * [change]

with ``j`` the lateral jerk in time at constant speed (``l''' v³``), Werling's lateral cost:
it prefers a quick manoeuvre for a small offset and a slow one for a whole lane, so the
receding replanning converges onto the lane centre.

When no candidate is clear the planner keeps its lane (the testbench's speed controller then
follows the target ahead) and says so in the plan's message.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planner.records import (
    ObstacleTrack,
    Plan,
    PlanningInput,
    PlanStatus,
    RefinedPath,
    StageTimes,
)

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class LatticeConfig:
    """Footprint [m], manoeuvre times [s], path length and spacing [m], margins, weights."""

    ego_length: float = 4.94
    ego_width: float = 1.87
    manoeuvre_times: tuple[float, ...] = (3.0, 4.0, 5.0, 6.0)
    min_length: float = 20.0
    horizon_time: float = 8.0
    min_horizon: float = 60.0
    ds: float = 2.0
    lateral_margin: float = 0.5
    time_gap: float = 0.5
    min_gap: float = 2.0
    w_jerk: float = 1.0
    w_time: float = 3.0
    w_lane: float = 5.0
    w_change: float = 2.0


def quintic(l0: float, dl0: float, ddl0: float, l1: float, length: float,
            u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """l, l', l'', l''' at ``u`` of the quintic from (l0, dl0, ddl0) at 0 to (l1, 0, 0) at
    ``length``, held at l1 beyond it."""
    L = length
    a = np.linalg.solve(
        np.array([[L**3, L**4, L**5], [3 * L**2, 4 * L**3, 5 * L**4],
                  [6 * L, 12 * L**2, 20 * L**3]]),
        np.array([l1 - l0 - dl0 * L - 0.5 * ddl0 * L**2, -dl0 - ddl0 * L, -ddl0]),
    )
    c = np.array([l0, dl0, 0.5 * ddl0, *a])
    v = np.minimum(u, L)
    inside = u < L
    l = sum(c[k] * v**k for k in range(6))
    dl = sum(k * c[k] * v ** (k - 1) for k in range(1, 6)) * inside
    ddl = sum(k * (k - 1) * c[k] * v ** (k - 2) for k in range(2, 6)) * inside
    dddl = (6 * c[3] + 24 * c[4] * v + 60 * c[5] * v**2) * inside
    return l, dl, ddl, dddl


def first_conflict(s: FloatArray, l: FloatArray, inp: PlanningInput,
                   cfg: LatticeConfig) -> float | None:
    """The first station where the ego at ``(s, l)`` overlaps a grown target box, or None."""
    ego = inp.ego
    t = (s - ego.s) / max(ego.speed, 1.0)
    worst: float | None = None
    for obs in inp.obstacles:
        if _follower(obs, inp, cfg):
            continue
        os, ol = obs.at(t)
        long_gap = 0.5 * (cfg.ego_length + obs.length) + max(cfg.min_gap,
                                                              cfg.time_gap * ego.speed)
        lat_gap = 0.5 * (cfg.ego_width + obs.width) + cfg.lateral_margin
        hit = (np.abs(s - os) < long_gap) & (np.abs(l - ol) < lat_gap)
        if hit.any():
            station = float(s[int(np.argmax(hit))])
            worst = station if worst is None else min(worst, station)
    return worst


def _follower(obs: ObstacleTrack, inp: PlanningInput, cfg: LatticeConfig) -> bool:
    behind = obs.s + 0.5 * obs.length < inp.ego.s - 0.5 * cfg.ego_length
    same_lane = abs(obs.l - inp.ego.l) < 0.5 * (cfg.ego_width + obs.width)
    return behind and same_lane


class LatticePlanner:
    """The quintic lattice (module docstring); satisfies :class:`planner.interface.Planner`."""

    name = "my-planner"

    def __init__(self, config: LatticeConfig) -> None:
        self.config = config

    def plan(self, inp: PlanningInput) -> Plan:
        """One cycle: build, check and rank the candidates."""
        cfg, ego, lanes = self.config, inp.ego, inp.lanes
        t0 = time.perf_counter()
        length = max(cfg.min_horizon, cfg.horizon_time * ego.speed)
        u = cfg.ds * np.arange(int(np.ceil(length / cfg.ds)) + 1)
        s = ego.s + u
        own = min(lanes.lane_centers, key=lambda c: abs(c - ego.l))
        half = 0.5 * cfg.ego_width
        best: tuple[float, RefinedPath] | None = None
        fallback: RefinedPath | None = None
        for centre in lanes.lane_centers:
            for manoeuvre in cfg.manoeuvre_times:
                l, dl, ddl, dddl = quintic(ego.l, ego.dl, ego.ddl, centre,
                                           max(cfg.min_length, manoeuvre * ego.speed), u)
                path = RefinedPath(s=s, l=l, dl=dl, ddl=ddl, dddl=dddl)
                if centre == own and fallback is None:
                    fallback = path
                if (l - half < lanes.l_right).any() or (l + half > lanes.l_left).any():
                    continue
                if first_conflict(s, l, inp, cfg) is not None:
                    continue
                speed = max(ego.speed, 1.0)
                jerk = float(np.sum((dddl * speed**3) ** 2) * cfg.ds / speed)
                cost = (cfg.w_jerk * jerk + cfg.w_time * manoeuvre
                        + cfg.w_lane * abs(centre - lanes.reference_l)
                        + cfg.w_change * (centre != own))
                if best is None or cost < best[0]:
                    best = (cost, path)
        times = StageTimes(total=time.perf_counter() - t0)
        if best is None:
            assert fallback is not None
            return Plan(planner=self.name, status=PlanStatus.OK,
                        message="no clear candidate; keeping lane behind the target",
                        grid=None, rough=None, corridor=None, path=fallback, times=times)
        return Plan(planner=self.name, status=PlanStatus.OK,
                    message=f"clear candidate, cost {best[0]:.3f}", grid=None, rough=None,
                    corridor=None, path=best[1], times=times)
