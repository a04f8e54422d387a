"""Occupancy of the grid cells (paper eq. 4), vectorised over obstacles, stations and cells;
compiled where the kernels are built (:class:`GridBoxes`)."""

from __future__ import annotations

import numpy as np

from planner import compiled
from planner.compiled import address
from planner.obstacles import BoxAlongPath, Prediction, arrival_speed, boxes_along_path
from planner.records import BoolArray, EgoFrenetState, FloatArray, LaneLayout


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


class GridBoxes:
    """The targets' boxes at the grid stations ``s`` (eqs. 2-3, inflated by ``inflate_s`` /
    ``inflate_l``), the targets :attr:`seen` (some box overlapping a station's cell is on the
    road) and, for given lateral cells, the occupancy (:meth:`occupancy`, eq. 4).

    Compiled where the kernels are built (``planner/csrc/grid.c``), else with
    :func:`boxes_along_path`, :func:`station_overlap` and :func:`occupancy`: the same boxes,
    flags and cells to the last bit.
    """

    def __init__(self, s: FloatArray, ds: float, prediction: Prediction, ego: EgoFrenetState,
                 inflate: tuple[float, float], lanes: LaneLayout) -> None:
        self._s, self._ds = s, ds
        self._lib = compiled.library()
        if self._lib is None:
            self._boxes = boxes_along_path(prediction, s, ego, *inflate)
            on_road = (self._boxes.l_max > lanes.l_right) & (self._boxes.l_min < lanes.l_left)
            self._rows = station_overlap(s, ds, self._boxes)
            self.seen: BoolArray = (self._rows & on_road).any(axis=1)
            return
        s = self._s = np.ascontiguousarray(s, dtype=float)
        rows = np.ascontiguousarray(prediction.rows, dtype=float)
        goal, lateral = (np.ascontiguousarray(a, dtype=float)
                         for a in (prediction.goal_l, prediction.lateral_speed))
        t = rows.shape[0]
        self._scratch = np.empty((4, t, s.size))
        self._rows = np.empty((t, s.size), dtype=bool)
        self.seen = np.empty(t, dtype=bool)
        self._lib.grid_boxes(s.size, address(s), ds, t, address(rows), address(goal),
                             address(lateral), ego.s, arrival_speed(ego), *inflate,
                             lanes.l_right, lanes.l_left, address(self._scratch),
                             address(self._rows), address(self.seen))

    def occupancy(self, l: FloatArray, dl: float) -> BoolArray:
        """Eq. 4 for the cells of centres ``l`` and width ``dl`` (:func:`occupancy`)."""
        if self._lib is None:
            return occupancy(self._s, l, self._ds, dl, self._boxes, self._rows)
        l = np.ascontiguousarray(l, dtype=float)
        occupied = np.zeros((self._s.size, l.size), dtype=bool)
        self._lib.grid_occupied(self._s.size, l.size, address(l), dl, self._rows.shape[0],
                                address(self._scratch), address(self._rows),
                                address(occupied))
        return occupied
