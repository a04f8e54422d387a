"""The ego's route through a CommonRoad lanelet network and the lanes beside it.

* Start: the lanelet under the planning problem's initial position whose direction is
  closest to the initial heading.
* Route (the reference line's lanelets): from the start lanelet back through predecessors
  and on through successors. At a fork it takes the successor from which a goal lanelet can
  still be reached (through successors and same-direction neighbours), else the one that
  turns least. Where the goal has no position (time or speed only) this is the ego's lane
  ahead.
* Lanes: the same-direction neighbours of every route lanelet, counted outwards (+1 the
  first lane on the left, -1 on the right); a lanelet beside only part of the route (a slip
  road merging in or out) makes a lane that begins or ends there.

What the testbench cannot represent is a :class:`~testbench.scenario.ScenarioError`:
an opposite-direction lanelet beside the route, a route lanelet in an intersection, a start
on no lanelet, a goal that the route's lanes do not reach.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from commonroad.scenario.intersection import Intersection
from commonroad.scenario.lanelet import Lanelet, LaneletNetwork

from testbench.scenario import ScenarioError


@dataclass(frozen=True)
class Route:
    """Route lanelet ids in driving order, the lanelets of each lateral rank (0 = the route),
    and the route's centre polyline (n, 2)."""

    lanelets: tuple[int, ...]
    ranks: dict[int, tuple[int, ...]]
    center: np.ndarray


def _direction(lanelet: Lanelet, at: int) -> float:
    v = lanelet.center_vertices
    i = min(max(at, 0), len(v) - 2)
    return math.atan2(v[i + 1, 1] - v[i, 1], v[i + 1, 0] - v[i, 0])


def _turn(a: Lanelet, b: Lanelet) -> float:
    d = _direction(b, 0) - _direction(a, len(a.center_vertices) - 2)
    return abs(math.atan2(math.sin(d), math.cos(d)))


def start_lanelet(net: LaneletNetwork, position: np.ndarray, heading: float, file: str) -> int:
    """The lanelet under ``position`` that runs closest to ``heading``."""
    ids = net.find_lanelet_by_position([np.asarray(position, dtype=float)])[0]
    if not ids:
        raise ScenarioError(file, "planningProblem.initialState.position",
                            f"on a lanelet; {tuple(position)} is on none")

    def misalignment(lid: int) -> float:
        lanelet = net.find_lanelet_by_id(lid)
        nearest = int(np.argmin(np.linalg.norm(lanelet.center_vertices - position, axis=1)))
        d = _direction(lanelet, nearest) - heading
        return abs(math.atan2(math.sin(d), math.cos(d)))

    return min(ids, key=misalignment)


def _neighbours(lanelet: Lanelet) -> list[int]:
    out = list(lanelet.successor)
    if lanelet.adj_left is not None and lanelet.adj_left_same_direction:
        out.append(lanelet.adj_left)
    if lanelet.adj_right is not None and lanelet.adj_right_same_direction:
        out.append(lanelet.adj_right)
    return out


def _reaches(net: LaneletNetwork, start: int, goals: set[int]) -> bool:
    seen, queue = {start}, deque([start])
    while queue:
        lid = queue.popleft()
        if lid in goals:
            return True
        for nxt in _neighbours(net.find_lanelet_by_id(lid)):
            if nxt not in seen:
                seen.add(nxt)
                queue.append(nxt)
    return False


def _walk(net: LaneletNetwork, start: int, forward: bool, goals: set[int]) -> list[int]:
    chain, seen = [], {start}
    current = net.find_lanelet_by_id(start)
    while True:
        options = [i for i in (current.successor if forward else current.predecessor)
                   if i not in seen]
        if not options:
            return chain
        if forward and goals:
            options = [i for i in options if _reaches(net, i, goals)] or options

        def turn(lid: int, cur: Lanelet = current) -> float:
            other = net.find_lanelet_by_id(lid)
            return _turn(cur, other) if forward else _turn(other, cur)

        nxt = min(options, key=turn)
        chain.append(nxt)
        seen.add(nxt)
        current = net.find_lanelet_by_id(nxt)


def _side(net: LaneletNetwork, lid: int, left: bool, file: str) -> list[int]:
    """Same-direction neighbours of ``lid`` outwards on one side."""
    out = []
    lanelet = net.find_lanelet_by_id(lid)
    while True:
        nxt = lanelet.adj_left if left else lanelet.adj_right
        if nxt is None:
            return out
        same = lanelet.adj_left_same_direction if left else lanelet.adj_right_same_direction
        if not same:
            raise ScenarioError(
                file, f"lanelet {lanelet.lanelet_id}",
                f"same-direction lanes beside the route; lanelet {nxt} on its "
                f"{'left' if left else 'right'} runs the opposite way (opposite-direction "
                "lanes on the route are not supported)")
        out.append(nxt)
        lanelet = net.find_lanelet_by_id(nxt)


def _intersection_lanelets(intersection: Intersection) -> set[int]:
    """Every lanelet an intersection names: incoming, outgoing (each turn) and crossing."""
    ids: set[int] = set()
    for group in intersection.incomings:
        ids |= set(group.incoming_lanelets or ()) | set(group.outgoing_right or ())
        ids |= set(group.outgoing_straight or ()) | set(group.outgoing_left or ())
    for group in intersection.outgoings:
        ids |= set(group.outgoing_lanelets or ())
    for group in intersection.crossings:
        ids |= set(group.crossing_lanelets or ())
    return ids


def find_route(net: LaneletNetwork, start: int, goals: set[int], file: str) -> Route:
    """The route from lanelet ``start`` and its lanes (module docstring)."""
    back = _walk(net, start, forward=False, goals=set())
    ahead = _walk(net, start, forward=True, goals=goals)
    lanelets = (*reversed(back), start, *ahead)
    ranks: dict[int, list[int]] = {0: list(lanelets)}
    for lid in lanelets:
        for left in (True, False):
            for k, other in enumerate(_side(net, lid, left, file), start=1):
                ranks.setdefault(k if left else -k, []).append(other)
    on_road = {lid for members in ranks.values() for lid in members}
    for intersection in net.intersections:
        shared = sorted(_intersection_lanelets(intersection) & on_road)
        if shared:
            raise ScenarioError(
                file, f"intersection {intersection.intersection_id}",
                f"a road without intersections; lanelet {shared[0]} of the route's lanes "
                "belongs to this intersection (intersections are not supported)")
    if goals and not goals & on_road:
        raise ScenarioError(
            file, "planningProblem.goalState",
            f"a goal on the route's lanes; no route from lanelet {start} through successors "
            f"and same-direction neighbours reaches the goal lanelets {sorted(goals)}")
    center = [net.find_lanelet_by_id(lid).center_vertices for lid in lanelets]
    points = np.concatenate([center[0]] + [c[1:] for c in center[1:]])
    return Route(lanelets, {k: tuple(v) for k, v in sorted(ranks.items())}, points)
