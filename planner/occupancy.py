"""Occupancy of the grid cells (paper eq. 4), vectorised over obstacles, stations and cells."""

from __future__ import annotations

import numpy as np

from planner.obstacles import BoxAlongPath
from planner.records import BoolArray, FloatArray


def station_overlap(s: FloatArray, ds: float, boxes: BoxAlongPath) -> BoolArray:
    """First line of eq. 4: ``s_i + ds/2 > s_min`` and ``s_i - ds/2 < s_max``.

    ``boxes`` holds (n_obstacles, n_stations) arrays (each obstacle at the ego's arrival time
    at each station); the result has the same shape.
    """
    half = 0.5 * ds
    return (s + half > boxes.s_min) & (s - half < boxes.s_max)


def occupancy(
    s: FloatArray, l: FloatArray, ds: float, dl: float, boxes: BoxAlongPath,
    rows: BoolArray | None = None,
) -> BoolArray:
    """Eq. 4: cell (i, j) is occupied when it intersects some obstacle box (strictly).

    Returns an (n_stations, n_lateral) boolean array. An empty obstacle set gives all False.
    ``rows`` is :func:`station_overlap` when the caller has it; only the boxes that overlap
    some station are tested against the cells.
    """
    occupied = np.zeros((s.size, l.size), dtype=bool)
    rows = station_overlap(s, ds, boxes) if rows is None else rows
    met = np.flatnonzero(rows.any(axis=1))
    if met.size == 0:
        return occupied
    half = 0.5 * dl
    lo = boxes.l_min[met, :, None]
    hi = boxes.l_max[met, :, None]
    cols = (l + half > lo) & (l - half < hi)
    np.any(rows[met, :, None] & cols, axis=0, out=occupied)
    return occupied
