"""Obstacle boxes in the Frenet frame (paper eqs. 2-3), shared by both planners.

A moving target is predicted at constant velocity, and a station ``s`` ahead of the ego is
tested against the target's box at the time the ego reaches ``s`` (travelling at its current
speed). Inflation is explicit: the caller says how much to add longitudinally and laterally
(for the proposed planner's grid, half the ego width plus a safety margin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.records import EgoFrenetState, FloatArray, ObstacleTrack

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
    """Time [s] at which the ego reaches each station, at its current speed (>= 0)."""
    speed = arrival_speed(ego)
    return np.maximum(np.asarray(stations, dtype=float) - ego.s, 0.0) / speed


def box_along_path(
    track: ObstacleTrack,
    stations: FloatArray,
    ego: EgoFrenetState,
    inflate_s: float = 0.0,
    inflate_l: float = 0.0,
) -> BoxAlongPath:
    """Eqs. 2-3 for ``track`` predicted to the ego's arrival time at each station.

    ``inflate_s`` / ``inflate_l`` are added on each side (half-sizes grow by that much).
    """
    t = arrival_times(stations, ego)
    s_c, l_c = track.at(t)
    half_len = 0.5 * track.length + inflate_s
    half_wid = 0.5 * track.width + inflate_l
    s_c = np.asarray(s_c, dtype=float)
    l_c = np.asarray(l_c, dtype=float)
    return BoxAlongPath(
        s_min=s_c - half_len, s_max=s_c + half_len, l_min=l_c - half_wid, l_max=l_c + half_wid
    )


def obstacle_rows(obstacles: tuple[ObstacleTrack, ...]) -> FloatArray:
    """Obstacles as an (n, 6) array of s, l, length, width, vs, vl (for logs and plots)."""
    return np.array(
        [[o.s, o.l, o.length, o.width, o.vs, o.vl] for o in obstacles], dtype=float
    ).reshape(-1, 6)


def boxes_along_path(
    tracks: tuple[ObstacleTrack, ...],
    stations: FloatArray,
    ego: EgoFrenetState,
    inflate_s: float = 0.0,
    inflate_l: float = 0.0,
) -> BoxAlongPath:
    """:func:`box_along_path` for all ``tracks`` at once: fields of shape (n_tracks, n_stations).

    Row ``k`` equals ``box_along_path(tracks[k], stations, ego, inflate_s, inflate_l)``.
    """
    t = arrival_times(stations, ego)[None, :]
    rows = obstacle_rows(tracks)
    s_c = rows[:, 0:1] + rows[:, 4:5] * t
    l_c = rows[:, 1:2] + rows[:, 5:6] * t
    half_len = 0.5 * rows[:, 2:3] + inflate_s
    half_wid = 0.5 * rows[:, 3:4] + inflate_l
    return BoxAlongPath(
        s_min=s_c - half_len, s_max=s_c + half_len, l_min=l_c - half_wid, l_max=l_c + half_wid
    )
