"""The corridor's and the grid's compiled kernels (planner/csrc/corridor.c, grid.c) against
their NumPy forms, to the last bit, on random situations: moving, oncoming, crossing and
off-road targets, targets the grid did not see, ties in the taper, both rate-limit modes."""

from __future__ import annotations

import numpy as np
import pytest

from planner import compiled
from planner.config import PredictionConfig, SafetyConfig
from planner.corridor import (
    cut_by_obstacles,
    cut_by_obstacles_numpy,
    lane_corridor,
    lane_index,
    lane_span,
    lane_span_numpy,
    rate_limited_bounds,
)
from planner.grid import lateral_cells
from planner.obstacles import Prediction
from planner.occupancy import GridBoxes
from planner.records import EgoFrenetState, LaneLayout, ObstacleTrack, RoughPath

LANES = LaneLayout.uniform(3, 3.5, 0)


@pytest.fixture(autouse=True)
def _built():
    assert compiled.library() is not None  # built here: the tests would not compare else


def _same_without_kernels(monkeypatch, function, *args):
    """``function(*args)`` gives the same arrays with the kernels and with their NumPy forms
    (the library made unavailable)."""
    fast = function(*args)
    with monkeypatch.context() as m:
        m.setattr(compiled, "library", lambda: None)
        slow = function(*args)
    assert all(np.array_equal(f, s) for f, s in zip(fast, slow, strict=True))


def _situation(rng: np.random.Generator, targets: int):
    ego = EgoFrenetState(s=rng.uniform(0, 500), l=rng.uniform(-1, 7), dl=0.0, ddl=0.0,
                         speed=rng.choice([0.0, rng.uniform(1, 35)]))
    ds = rng.choice([2.5, 5.0, 8.5])
    stations = ego.s - rng.uniform(0, 3) + ds * np.arange(41)
    tracks = tuple(
        ObstacleTrack(id=str(k), s=ego.s + rng.uniform(-40, 200), l=rng.uniform(-4, 10),
                      length=rng.uniform(3, 15), width=rng.uniform(1.5, 2.6),
                      vs=rng.choice([ego.speed, rng.uniform(-30, 40)]),
                      vl=rng.choice([0.0, rng.uniform(-1.5, 1.5)]))
        for k in range(targets))
    prediction = Prediction.of(tracks, LANES, PredictionConfig())
    rough_s = np.sort(stations[0] + rng.uniform(0, 40 * ds, size=60))
    rough = RoughPath(s=rough_s, l=np.cumsum(rng.normal(scale=0.4, size=60)) + ego.l)
    lo = rng.uniform(-1.75, 2, size=41)
    hi = lo + rng.uniform(0.5, 6, size=41)
    ref_lo = lo + rng.uniform(0, 0.5, size=41)
    ref_hi = np.maximum(hi - rng.uniform(0, 0.5, size=41), ref_lo)
    seen = None if rng.uniform() < 0.3 else rng.uniform(size=targets) < 0.7
    slope = rng.choice([0.0, rng.uniform(0.01, 0.2)])
    return (stations, rough, ego, prediction, LANES, SafetyConfig(), (lo, hi), (ref_lo, ref_hi),
            slope, seen, rng.choice([0.0, rng.uniform(0, 20)]))


@pytest.mark.parametrize("seed", range(4))
def test_cut_by_obstacles_is_its_numpy_form(seed):
    rng = np.random.default_rng(seed)
    cut = 0
    for case in range(150):
        args = _situation(rng, targets=case % 6 + 1)
        got, want = cut_by_obstacles(*args), cut_by_obstacles_numpy(*args)
        assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True)), case
        cut += not np.array_equal(got[0], args[6][0]) or not np.array_equal(got[1], args[6][1])
    assert cut > 30  # the cases cut the constraint, not only the reference


def test_cut_by_obstacles_leaves_its_inputs_alone():
    args = _situation(np.random.default_rng(9), targets=4)
    before = [a.copy() for a in (*args[6], *args[7])]
    cut_by_obstacles(*args)
    assert all(np.array_equal(a, b) for a, b in zip((*args[6], *args[7]), before, strict=True))


def test_lane_span_and_lane_corridor_are_their_numpy_forms(monkeypatch):
    rng = np.random.default_rng(5)
    for _ in range(200):
        # whole metres, and samples on stations and at the window's ends: the ties are exact
        stations = float(rng.integers(0, 50)) + float(rng.integers(1, 9)) * np.arange(41)
        reach, window = rng.choice([0.0, 5.0]), rng.choice([0.0, float(rng.integers(10, 150))])
        ties = np.concatenate([stations[::4] - reach, stations[::5] + max(window, reach)])
        sample_s = np.sort(np.concatenate(
            [rng.uniform(stations[0] - 20, stations[-1] + 20, size=60), ties]))
        sample_l = rng.uniform(-3, 9, size=sample_s.size)
        lane = lane_index(sample_l, LANES)
        own = lane_index(np.interp(stations, sample_s, sample_l), LANES)
        got = lane_span(stations, sample_s, lane, own, reach, max(window, reach), 3)
        want = lane_span_numpy(stations, sample_s, lane, own, reach, max(window, reach), 3)
        assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))
        _same_without_kernels(monkeypatch, lane_corridor, stations, sample_s, sample_l, LANES,
                              window, reach)


def test_rate_limited_bounds_are_the_python_recurrence(monkeypatch):
    rng = np.random.default_rng(6)
    for _ in range(200):
        stations = rng.uniform(1, 9) * np.arange(41)
        l_min = rng.uniform(-2, 2, size=41)
        l_max = l_min + rng.uniform(0.1, 5, size=41)
        start = tuple(sorted(rng.uniform(-3, 6, size=2)))
        slope = rng.uniform(0.01, 0.3)
        _same_without_kernels(monkeypatch, rate_limited_bounds, stations, l_min, l_max, start,
                              slope, True)


def test_the_grid_boxes_are_their_numpy_form(monkeypatch):
    """Seen targets and occupied cells of the compiled grid kernel (planner/csrc/grid.c)
    against boxes_along_path, station_overlap and occupancy, on whole grids."""
    rng = np.random.default_rng(8)
    occupied = 0
    for case in range(150):
        stations, _, ego, prediction, lanes, *_ = _situation(rng, targets=case % 5)
        ds = float(stations[1] - stations[0])
        inflate = (rng.uniform(0, 10), rng.uniform(1, 2))
        if case % 2:  # static boxes on a lattice: their edges fall exactly on cell edges
            ego = EgoFrenetState(s=100.0, l=0.0, dl=0.0, ddl=0.0, speed=20.0)
            ds, stations = 5.0, 100.0 + 5.0 * np.arange(41)
            tracks = tuple(ObstacleTrack(id=str(k), s=float(rng.integers(100, 300)),
                                         l=0.25 * float(rng.integers(-4, 24)),
                                         length=float(rng.integers(2, 8)), width=2.0)
                           for k in range(case % 5))
            prediction = Prediction.of(tracks, lanes, PredictionConfig())
            inflate = (float(rng.integers(0, 3)), 1.0)
        l = lateral_cells(lanes, 0.5, 1.868)
        fast = GridBoxes(stations, ds, prediction, ego, inflate, lanes)
        with monkeypatch.context() as m:
            m.setattr(compiled, "library", lambda: None)
            slow = GridBoxes(stations, ds, prediction, ego, inflate, lanes)
        assert np.array_equal(fast.seen, slow.seen)
        assert np.array_equal(fast.occupancy(l, 0.5), slow.occupancy(l, 0.5))
        occupied += fast.occupancy(l, 0.5).any()
    assert occupied > 50
