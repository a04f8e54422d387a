"""Rough path search on the Frenet grid (paper eqs. 5-10).

The graph: node (i, j) is the cell at station i, lateral index j (0 = leftmost, see
:mod:`planner.grid`). Edges go only from station i to i + 1, to a free lateral cell at most
``max_cells`` away; the transition cost is C = C_b + C_p (eq. 5) with C_b from the move
direction (eq. 6) and C_p from the target cell's offset to the reference lane (eq. 7).
Occupied cells are impassable; the road edges are the grid's first and last lateral cell. The
start cell (the ego's own cell at station 0) is free by definition.

Two implementations give identical results:

* :func:`search_layered` (production): relaxes one station layer at a time (compiled, or
  with NumPy where the kernels cannot be built: :func:`relax_layers`). The
  graph is a layered DAG with positive costs, so every path to a node at station i + 1 passes
  through station i. Dijkstra settles nodes in order of distance; no node of layer i + 1 can
  improve a node of layer <= i, so once layer i is relaxed from all of layer i - 1 its
  distances are final, exactly the values Dijkstra settles (eq. 8 applied in topological
  order). The heap is therefore unnecessary.
* :func:`search_heap`: textbook Dijkstra with :mod:`heapq`, kept as the reference.

Ties are broken the same way in both: among predecessors giving the same distance the one
with the smallest lateral index wins, and the end cell of eq. 9 is the smallest ``j`` of the
minimal distances.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planner import compiled
from planner.compiled import address
from planner.config import CostConfig
from planner.records import BoolArray, FloatArray, PlannerInputError

IntArray = NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class SearchResult:
    """Distances d(i, j) (inf where unreachable), predecessor lateral index (-1 where none),
    and the backtracked path (eqs. 9-10): one lateral index per station, or None."""

    dist: FloatArray
    parent: IntArray
    cells: IntArray | None

    @property
    def cost(self) -> float:
        """Cost of the rough path (inf when there is none)."""
        return float(self.dist[-1].min())


def cell_penalty(
    l: FloatArray, l0: float, cost: CostConfig, right_l0: float | None = None
) -> FloatArray:
    """C_p of eq. 7 for cells at lateral offsets ``l`` (``l0`` = reference lane centre).

    ``right_l0`` (not in the paper; None: ``l0``): where it lies right of ``l0``, the cells
    between it and ``l0`` cost ``penalty_left`` instead of ``penalty_right``, which then
    applies right of ``right_l0`` only. With a goal's lane left of the ego's reference lane
    as ``l0`` (:mod:`planner.goal`), that reference lane as ``right_l0`` keeps the ego's
    lanes between them a mild detour, not the 1e5 of a pass on the right, which made the
    rough path cross into the goal's lane at the steepest slope the grid allows."""
    penalty = np.full(l.shape, cost.penalty_center)
    penalty[l > l0 + cost.center_band] = cost.penalty_left
    floor = l0 if right_l0 is None else min(l0, right_l0)
    penalty[(l < l0 - cost.center_band) & (l >= floor - cost.center_band)] = cost.penalty_left
    penalty[l < floor - cost.center_band] = cost.penalty_right
    return penalty


def basic_cost(j: int, p: int, cost: CostConfig) -> float:
    """C_b of eq. 6 for a move from lateral index ``j`` to ``p`` (smaller index = left)."""
    if p == j:
        return cost.straight
    return cost.left if p < j else cost.right


def _check(occupied: BoolArray, start: int, max_cells: int) -> None:
    if occupied.ndim != 2 or occupied.shape[0] < 1 or occupied.shape[1] < 1:
        raise PlannerInputError(f"occupancy has shape {occupied.shape}; expected (n_s, n_l) >= 1")
    if not 0 <= start < occupied.shape[1]:
        raise PlannerInputError(f"start cell {start} outside 0..{occupied.shape[1] - 1}")
    if max_cells < 0:
        raise PlannerInputError(f"max_cells is {max_cells}; expected >= 0")


def backtrack(dist: FloatArray, parent: IntArray) -> IntArray | None:
    """Eqs. 9-10: from j* = argmin_j d(n_s, j) follow the predecessors back to station 0
    (compiled form in ``planner/csrc/layered_search.c``)."""
    j = int(np.argmin(dist[-1]))
    if not np.isfinite(dist[-1, j]):
        return None
    rows = parent.tolist()  # plain ints: the walk is sequential, one lookup per station
    cells = [0] * len(rows)
    for i in range(len(rows) - 1, -1, -1):
        cells[i] = j
        j = rows[i][j]
    return np.array(cells, dtype=np.int64)


def entry_costs(
    l: FloatArray, l0: float, cost: CostConfig, max_cells: int, right_l0: float | None = None
) -> FloatArray:
    """``entry[j, m]``: C = C_b + C_p (eqs. 5-7) of entering lateral cell j from cell
    ``j + m - max_cells`` of the station before (m = 0 .. 2 max_cells); ``right_l0``:
    :func:`cell_penalty`."""
    # offsets -k .. k: a source to the right (larger index) of the target is a move left
    move = np.array([cost.right] * max_cells + [cost.straight] + [cost.left] * max_cells)
    return move[None, :] + cell_penalty(l, l0, cost, right_l0)[:, None]


def relax_layers_numpy(
    occupied: BoolArray, entry: FloatArray, start: int, max_cells: int
) -> tuple[FloatArray, IntArray]:
    """Distances d(i, j) and predecessors (eq. 8) by relaxing one station layer at a time
    from the start cell (module docstring); the NumPy form of the compiled
    ``relax_layers`` (``planner/csrc/layered_search.c``).

    ``trans[i, j, m]`` is the cost of entering cell (i, j) from lateral index ``j + m - k``
    (inf into an occupied cell), and the distances live in an inf-padded ``(n_s, n_l + 2k)``
    array whose sliding-window view gives, for every cell of layer i, its 2k + 1 candidate
    predecessors of layer i - 1 without copying. One layer is then three NumPy calls (add,
    argmin, min); ``argmin`` returns the first minimum, i.e. the smallest predecessor index
    (the tie rule). The predecessors are recovered from the winning offsets after the loop.
    """
    n_s, n_l = occupied.shape
    k = max_cells
    trans = np.where(occupied[:, :, None], np.inf, entry[None, :, :])
    padded = np.full((n_s, n_l + 2 * k), np.inf)
    padded[0, k + start] = 0.0
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * k + 1, axis=1)
    dist = padded[:, k : k + n_l]
    best = np.empty((n_s, n_l), dtype=np.intp)
    best[0] = k
    cand = np.empty((n_l, 2 * k + 1))
    for i in range(1, n_s):
        np.add(windows[i - 1], trans[i], out=cand)
        cand.argmin(axis=1, out=best[i])
        cand.min(axis=1, out=dist[i])
    reached = np.isfinite(dist)
    parent = np.where(reached, np.arange(n_l)[None, :] + (best - k), -1)
    parent[0] = -1
    return np.ascontiguousarray(dist), parent.astype(np.int64)


def search_layered(
    occupied: BoolArray, l: FloatArray, start: int, l0: float, cost: CostConfig, max_cells: int,
    right_l0: float | None = None,
) -> SearchResult:
    """Layer-by-layer relaxation (eq. 8) and the backtracked path (eqs. 9-10), see the module
    docstring: compiled where the kernels are built (:mod:`planner.compiled`), else
    :func:`relax_layers_numpy` and :func:`backtrack` (the same bits); ``right_l0``:
    :func:`cell_penalty`."""
    _check(occupied, start, max_cells)
    entry = entry_costs(l, l0, cost, max_cells, right_l0)
    lib = compiled.library()
    if lib is None:
        dist, parent = relax_layers_numpy(occupied, entry, start, max_cells)
        return SearchResult(dist=dist, parent=parent, cells=backtrack(dist, parent))
    n_s, n_l = occupied.shape
    blocked = np.ascontiguousarray(occupied).view(np.uint8)
    dist = np.empty((n_s, n_l))
    parent = np.empty((n_s, n_l), dtype=np.int64)
    cells = np.empty(n_s, dtype=np.int64)
    found = lib.layered_search(n_s, n_l, max_cells, address(blocked), address(entry),
                               start, address(dist), address(parent), address(cells))
    return SearchResult(dist=dist, parent=parent, cells=cells if found else None)


def search_heap(
    occupied: BoolArray, l: FloatArray, start: int, l0: float, cost: CostConfig, max_cells: int,
    right_l0: float | None = None,
) -> SearchResult:
    """Textbook Dijkstra with a binary heap (eq. 8), the reference for :func:`search_layered`.

    An equal-distance relaxation from a smaller lateral index replaces the predecessor (the
    tie rule); it never changes a distance, so settled nodes stay settled.
    """
    _check(occupied, start, max_cells)
    n_s, n_l = occupied.shape
    penalty = cell_penalty(l, l0, cost, right_l0)
    dist = np.full((n_s, n_l), np.inf)
    parent = np.full((n_s, n_l), -1, dtype=np.int64)
    dist[0, start] = 0.0
    heap: list[tuple[float, int, int]] = [(0.0, 0, start)]
    while heap:
        d, i, j = heapq.heappop(heap)
        if d > dist[i, j] or i == n_s - 1:
            continue
        for p in range(max(0, j - max_cells), min(n_l, j + max_cells + 1)):
            if occupied[i + 1, p]:
                continue
            nd = d + (basic_cost(j, p, cost) + float(penalty[p]))
            if nd < dist[i + 1, p]:
                dist[i + 1, p] = nd
                parent[i + 1, p] = j
                heapq.heappush(heap, (nd, i + 1, p))
            elif nd == dist[i + 1, p] and j < parent[i + 1, p]:
                parent[i + 1, p] = j
    return SearchResult(dist=dist, parent=parent, cells=backtrack(dist, parent))
