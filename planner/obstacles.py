"""Obstacle boxes in the Frenet frame (paper eqs. 2-3) and target prediction, shared by both
planners.

Prediction (:class:`Prediction`): a target moves along the road at its current ``vs``.
Laterally, a target whose lateral speed ``|vl|`` is at least
:attr:`PredictionConfig.lane_change_speed` is taken to be changing lanes: it is predicted to
move toward the centre of the lane it is heading for (the first lane centre beyond its ``l``
in the direction of ``vl``) at its current lateral speed, but no slower than what completes
the move within :attr:`PredictionConfig.lane_change_time`, and to stay on that centre. Any
other target keeps its ``l``. Extrapolating ``vl`` for the whole horizon instead puts a cut-in
moving 2 m/s sideways 10 m past its destination after 5 s, across every lane the ego could
pass in; and a lane change that has just begun (a few cm/s) straddles two lanes for the whole
horizon. The prediction uses only the track's state and the lane layout; a target with no
lane centre in the direction it moves keeps its ``l``.

A station ``s`` is tested against the target's box at the time the ego reaches ``s``
(travelling at its current speed; for a station behind the ego, the time it was there).
Inflation is explicit: the caller says how much to add longitudinally and laterally (for the
proposed planner's grid, half the ego width plus a safety margin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.config import PredictionConfig
from planner.records import EgoFrenetState, FloatArray, LaneLayout, ObstacleTrack

_MIN_SPEED = 0.1  # [m/s] below this the ego is treated as crawling at this speed


@dataclass(frozen=True, eq=False)
class BoxAlongPath:
    """Obstacle extents (eqs. 2-3) evaluated at a series of ego stations.

    For each station ``s[k]`` the target box at the ego's arrival time there:
    ``[s_min[k], s_max[k]] x [l_min[k], l_max[k]]``.
    """

    s_min: FloatArray
    s_max: FloatArray
    l_min: FloatArray
    l_max: FloatArray


def arrival_speed(ego: EgoFrenetState) -> float:
    """The speed [m/s] the arrival times are computed with: the ego's, at least crawling."""
    return max(ego.speed, _MIN_SPEED)


def arrival_times(stations: FloatArray, ego: EgoFrenetState) -> FloatArray:
    """Time [s] at which the ego reaches each station at its current speed; negative for a
    station behind it (when it was there, so a plan that starts at the road-grid station
    behind the ego sees the same box there from cycle to cycle)."""
    speed = arrival_speed(ego)
    return (np.asarray(stations, dtype=float) - ego.s) / speed


def obstacle_rows(obstacles: tuple[ObstacleTrack, ...]) -> FloatArray:
    """Obstacles as an (n, 6) array of s, l, length, width, vs, vl (for logs and plots)."""
    return np.array(
        [[o.s, o.l, o.length, o.width, o.vs, o.vl] for o in obstacles], dtype=float
    ).reshape(-1, 6)


def destination_l(l: float, vl: float, lanes: LaneLayout) -> float:
    """The first lane centre beyond ``l`` in the direction of ``vl``; ``l`` itself when
    ``vl`` = 0 or no lane centre lies that way."""
    if vl > 0.0:
        return min((c for c in lanes.lane_centers if c > l), default=l)
    if vl < 0.0:
        return max((c for c in lanes.lane_centers if c < l), default=l)
    return l


@dataclass(frozen=True, eq=False)
class Prediction:
    """The predicted motion of every target of one planning cycle (module docstring).

    ``rows`` is :func:`obstacle_rows` of the tracks; ``goal_l`` where each target's lateral
    motion ends and ``lateral_speed`` [m/s] how fast it gets there (0 for a target keeping its
    lane).
    """

    tracks: tuple[ObstacleTrack, ...]
    rows: FloatArray
    goal_l: FloatArray
    lateral_speed: FloatArray

    @staticmethod
    def of(
        tracks: tuple[ObstacleTrack, ...], lanes: LaneLayout, config: PredictionConfig
    ) -> Prediction:
        """The prediction of ``tracks`` on ``lanes``."""
        goal, speed = [], []
        for track in tracks:  # a handful of targets: plain floats
            end = track.l
            if abs(track.vl) >= config.lane_change_speed:
                end = destination_l(track.l, track.vl, lanes)
            goal.append(end)
            move = abs(end - track.l)
            speed.append(max(abs(track.vl), move / config.lane_change_time) if move else 0.0)
        return Prediction(tracks, obstacle_rows(tracks), np.array(goal), np.array(speed))

    def centres(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Centres (s, l) of every target at times ``t`` [s]: (n_targets, n_times) each."""
        t = np.asarray(t, dtype=float)[None, :]
        l, goal = self.rows[:, 1:2], self.goal_l[:, None]
        step = np.minimum(self.lateral_speed[:, None] * t, np.abs(goal - l))
        return self.rows[:, 0:1] + self.rows[:, 4:5] * t, l + np.sign(goal - l) * step


def boxes_along_path(
    prediction: Prediction,
    stations: FloatArray,
    ego: EgoFrenetState,
    inflate_s: float = 0.0,
    inflate_l: float = 0.0,
) -> BoxAlongPath:
    """Eqs. 2-3 for every target, predicted to the ego's arrival time at each station: fields
    of shape (n_targets, n_stations). ``inflate_s`` / ``inflate_l`` are added on each side
    (half-sizes grow by that much)."""
    s_c, l_c = prediction.centres(arrival_times(stations, ego))
    half_len = 0.5 * prediction.rows[:, 2:3] + inflate_s
    half_wid = 0.5 * prediction.rows[:, 3:4] + inflate_l
    return BoxAlongPath(
        s_min=s_c - half_len, s_max=s_c + half_len, l_min=l_c - half_wid, l_max=l_c + half_wid
    )
