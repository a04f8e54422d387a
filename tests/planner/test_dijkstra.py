import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import compiled
from planner.config import CostConfig
from planner.dijkstra import (
    backtrack,
    basic_cost,
    cell_penalty,
    entry_costs,
    relax_layers_numpy,
    search_heap,
    search_layered,
)

COST = CostConfig()
SEARCHES = (search_layered, search_heap)


def test_cost_terms_eqs_6_7():
    l = np.array([1.0, 0.1, 0.0, -0.1, -0.5])
    np.testing.assert_array_equal(cell_penalty(l, 0.0, COST), [0.5, 0.1, 0.1, 0.1, 1e5])
    assert basic_cost(2, 2, COST) == 1.0
    assert basic_cost(2, 1, COST) == 1.1  # smaller index = left
    assert basic_cost(2, 3, COST) == 1.5


def test_one_relaxation_by_hand():
    # 2 stations, cells l = [0.5, 0, -0.5] (left, reference, right), start in the middle
    l = np.array([0.5, 0.0, -0.5])
    occ = np.zeros((2, 3), dtype=bool)
    for search in SEARCHES:
        res = search(occ, l, 1, 0.0, COST, 1)
        # eq. 8: d(1, j) = d(0, 1) + C_b + C_p
        np.testing.assert_allclose(res.dist[1], [1.1 + 0.5, 1.0 + 0.1, 1.5 + 1e5])
        assert res.cells.tolist() == [1, 1]
    occ[1, 1] = True
    for search in SEARCHES:
        res = search(occ, l, 1, 0.0, COST, 1)
        assert res.cells.tolist() == [1, 0] and np.isinf(res.dist[1, 1])


def brute_force(occ, l, start, l0, cost, k):
    """Minimal cost to each end cell by enumerating every lateral sequence."""
    n_s, n_l = occ.shape
    pen = cell_penalty(l, l0, cost)
    best = np.full(n_l, np.inf)
    for seq in itertools.product(range(n_l), repeat=n_s - 1):
        path = (start, *seq)
        if any(abs(a - b) > k for a, b in itertools.pairwise(path)):
            continue
        if any(occ[i, j] for i, j in enumerate(path) if i > 0):
            continue
        c = 0.0
        for a, b in itertools.pairwise(path):
            c = c + (basic_cost(a, b, cost) + float(pen[b]))
        best[path[-1]] = min(best[path[-1]], c)
    return best


@settings(max_examples=60, deadline=None)
@given(
    n_s=st.integers(2, 5),
    n_l=st.integers(1, 4),
    k=st.integers(0, 2),
    data=st.data(),
)
def test_both_searches_equal_brute_force(n_s, n_l, k, data):
    occ = np.array(
        data.draw(st.lists(st.booleans(), min_size=n_s * n_l, max_size=n_s * n_l)), dtype=bool
    ).reshape(n_s, n_l)
    start = data.draw(st.integers(0, n_l - 1))
    l = 0.5 * (n_l // 2 - np.arange(n_l))
    expected = brute_force(occ, l, start, 0.0, COST, k)
    layered = search_layered(occ, l, start, 0.0, COST, k)
    heap = search_heap(occ, l, start, 0.0, COST, k)
    np.testing.assert_array_equal(layered.dist, heap.dist)
    np.testing.assert_allclose(layered.dist[-1], expected, rtol=1e-12)
    reached = np.isfinite(layered.dist)
    np.testing.assert_array_equal(layered.parent[reached], heap.parent[reached])
    if np.isfinite(expected).any():
        assert layered.cells is not None and heap.cells is not None
        np.testing.assert_array_equal(layered.cells, heap.cells)
        # the backtracked path is valid and its cost is the optimum
        path = layered.cells
        assert path[0] == start
        assert np.all(np.abs(np.diff(path)) <= k)
        assert not occ[np.arange(1, n_s), path[1:]].any()
        pen = cell_penalty(l, 0.0, COST)
        c = sum(basic_cost(a, b, COST) + pen[b] for a, b in itertools.pairwise(path.tolist()))
        np.testing.assert_allclose(c, expected.min(), rtol=1e-12)
        assert path[-1] == int(np.argmin(expected))
    else:
        assert layered.cells is None and heap.cells is None


@settings(max_examples=200, deadline=None)
@given(
    n_s=st.integers(1, 90),
    n_l=st.integers(1, 20),
    k=st.integers(0, 3),
    fill=st.floats(0.0, 0.7),
    seed=st.integers(0, 2**32 - 1),
)
def test_compiled_search_gives_the_numpy_forms_bits(n_s, n_l, k, fill, seed):
    # grids of the planner's sizes (82 x 17, k = 2 at 110 km/h) and beyond, most blocked
    rng = np.random.default_rng(seed)
    occ = rng.random((n_s, n_l)) < fill
    start = int(rng.integers(n_l))
    occ[0, start] = False
    l = 0.5 * (n_l // 2 - np.arange(n_l))
    l0 = float(l[int(rng.integers(n_l))])
    assert compiled.library() is not None  # built here: the test would not compare else
    got = search_layered(occ, l, start, l0, COST, k)
    dist, parent = relax_layers_numpy(occ, entry_costs(l, l0, COST, k), start, k)
    assert np.array_equal(got.dist, dist) and np.array_equal(got.parent, parent)
    cells = backtrack(dist, parent)
    assert (got.cells is None) == (cells is None)
    assert cells is None or np.array_equal(got.cells, cells)
