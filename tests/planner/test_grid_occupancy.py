import numpy as np
import pytest

from planner.config import EgoGeometry, GridConfig, PredictionConfig, SafetyConfig
from planner.grid import build_grid, covering_step, grid_stations, lateral_cells
from planner.obstacles import BoxAlongPath, Prediction, boxes_along_path
from planner.occupancy import occupancy, station_overlap
from planner.records import EgoFrenetState, LaneLayout, ObstacleTrack, PlannerInputError

EGO = EgoFrenetState(s=100.0, l=0.0, dl=0.0, ddl=0.0, speed=20.0)


def _predicted(tracks, lanes):
    return Prediction.of(tuple(tracks), lanes, PredictionConfig())


def test_eq1_stations_and_lateral_cells():
    s = grid_stations(100.0, 2.5, 10.0)
    np.testing.assert_allclose(s, [100.0, 102.5, 105.0, 107.5, 110.0])
    lanes = LaneLayout.uniform(2, 3.5, 0)  # road -1.75 .. 5.25, l0 = 0
    l = lateral_cells(lanes, 0.5, 1.868)
    # centre may range over [-1.75 + 0.934, 5.25 - 0.934] = [-0.816, 4.316]
    # n_left = floor(4.316 / 0.5) = 8, n_right = floor(0.816 / 0.5) = 1
    np.testing.assert_allclose(l, 0.5 * (8 - np.arange(10)))
    assert l[0] == 4.0 and l[-1] == -0.5 and 0.0 in l


def _box(s_min, s_max, l_min, l_max, n):
    return BoxAlongPath(*(np.full((1, n), v) for v in (s_min, s_max, l_min, l_max)))


def test_eq4_strict_inequalities_on_cell_edges():
    s = np.array([0.0, 2.0, 4.0])
    l = np.array([1.0, 0.0, -1.0])
    # box exactly touching the edge of station 0 (s + ds/2 = 1) and of cell l = 1 (l - dl/2 = 0.5)
    occ = occupancy(s, l, 2.0, 1.0, _box(1.0, 3.0, -0.5, 0.5, 3))
    # station 0: s+1 = 1 > 1 false; station 1: 3 > 1 and 1 < 3 true; station 2: 3 < 3 false
    # l = 1: 0.5 < 0.5 false; l = 0: true; l = -1: -0.5 > -0.5 false
    expected = np.zeros((3, 3), dtype=bool)
    expected[1, 1] = True
    np.testing.assert_array_equal(occ, expected)
    occ = occupancy(s, l, 2.0, 1.0, _box(0.999, 3.001, -0.501, 0.501, 3))
    expected[0:3, 0:3] = True
    np.testing.assert_array_equal(occ, expected)


def test_stacked_boxes_equal_single_boxes():
    tracks = (
        ObstacleTrack("a", s=130.0, l=0.0, length=4.7, width=1.8, vs=15.0, vl=0.2),
        ObstacleTrack("b", s=90.0, l=3.5, length=5.0, width=2.0, vs=25.0),
    )
    st = grid_stations(100.0, 2.5, 50.0)
    lanes = LaneLayout.uniform(3, 3.5, 0)
    both = boxes_along_path(_predicted(tracks, lanes), st, EGO, 1.0, 1.2)
    for k, tr in enumerate(tracks):
        one = boxes_along_path(_predicted((tr,), lanes), st, EGO, 1.0, 1.2)
        for name in ("s_min", "s_max", "l_min", "l_max"):
            np.testing.assert_allclose(getattr(both, name)[k], getattr(one, name)[0])


def test_adaptive_mode_and_moving_target_at_arrival_time():
    lanes = LaneLayout.uniform(3, 3.5, 0)
    cfg, safety, geo = GridConfig(), SafetyConfig(0.3, 1.0, 0.0), EgoGeometry()
    grid = build_grid(EGO, _predicted((), lanes), lanes, 200.0, 2.5, cfg, safety, geo)
    assert grid.mode == "cruise" and grid.dl == 0.0 and grid.l.tolist() == [0.0]
    assert not grid.occupied.any() and grid.s[0] == EGO.s and grid.s[-1] == EGO.s + 200.0
    # target 20 m ahead at 10 m/s while the ego drives 20 m/s: meets at 40 m ahead (t = 2 s)
    tr = ObstacleTrack("t", s=120.0, l=0.0, length=4.0, width=2.0, vs=10.0)
    grid = build_grid(EGO, _predicted((tr,), lanes), lanes, 200.0, 2.5, cfg, safety, geo)
    assert grid.mode == "fine"
    rows = np.flatnonzero(grid.occupied.any(axis=1))
    # box centre at station s: 120 + 10 (s - 100) / 20; half length 2 + 1 (margin)
    centre = 120.0 + 0.5 * (grid.s - 100.0)
    inside = (grid.s + 1.25 > centre - 3.0) & (grid.s - 1.25 < centre + 3.0)
    np.testing.assert_array_equal(rows, np.flatnonzero(inside))
    assert 140.0 in grid.s[rows]
    # laterally inflated by w/2 + margin: |l| < 1 + 0.934 + 0.3 + dl/2
    cols = np.flatnonzero(grid.occupied[rows[0]])
    assert np.all(np.abs(grid.l[cols]) < 1.0 + 0.934 + 0.3 + 0.25)
    assert np.all(np.abs(np.delete(grid.l, cols)) >= 1.0 + 0.934 + 0.3 + 0.25)


def test_ego_that_does_not_fit_is_an_input_error():
    lanes = LaneLayout(
        l_right=-0.5, l_left=0.5, lane_width=1.0, lane_centers=(0.0,), reference_l=0.0
    )
    with pytest.raises(PlannerInputError, match="reference_l"):
        lateral_cells(lanes, 0.5, 1.868)


def test_grid_step_and_lateral_cells_scale_with_the_mpc_step():
    cfg = GridConfig()
    assert cfg.step(8.5) == 4.25 and cfg.step(0.4) == cfg.ds_min == 0.5
    # max slope 0.2 with 0.5 m cells: 1 cell per 2.5 m, ceil(0.2 * 4.25 / 0.5) = 2 per 4.25 m
    assert [cfg.lateral_cells(ds) for ds in (1.25, 2.5, 4.25, 5.0, 5.01)] == [1, 1, 2, 2, 3]
    for ds in (1.25, 2.5, 3.0, 4.25, 5.0):
        assert cfg.lateral_cells(ds) * cfg.dl / ds >= cfg.max_slope - 1e-12


def test_covering_step_keeps_every_box_on_a_station():
    # ego 20 m/s; inflated lengths 4 + 2 * 3 = 10 m
    slow = ObstacleTrack("a", s=150.0, l=0.0, length=4.0, width=2.0, vs=10.0)
    oncoming = ObstacleTrack("b", s=400.0, l=3.5, length=4.0, width=2.0, vs=-40.0)
    assert covering_step((), EGO, 3.0) == np.inf
    assert covering_step((slow,), EGO, 3.0) == pytest.approx(10.0)
    # |1 - (-40 / 20)| = 3: the cell slides 3 ds per station, at most 10 m
    assert covering_step((slow, oncoming), EGO, 3.0) == pytest.approx(10.0 / 3.0)
    lanes = LaneLayout.uniform(2, 3.5, 0)
    safety, cfg, geo = SafetyConfig(0.3, 3.0, 0.0), GridConfig(), EgoGeometry()
    missed_at_8 = 0
    for s_b in np.arange(400.0, 424.0, 0.75):  # every phase of the target against the stations
        track = ObstacleTrack("b", s=s_b, l=3.5, length=4.0, width=2.0, vs=-40.0)
        both = _predicted((slow, track), lanes)
        grid = build_grid(EGO, both, lanes, 300.0, 8.0, cfg, safety, geo)
        assert grid.ds == pytest.approx(10.0 / 3.0)
        assert grid.occupied[:, grid.l > 2.0].any()
        # the uncapped 8 m step lets the cell slide 24 m > 8 + 10 m per station: some phases miss
        s8 = grid_stations(EGO.s, 8.0, 300.0)
        boxes = boxes_along_path(_predicted((track,), lanes), s8, EGO, 3.0)
        missed_at_8 += not station_overlap(s8, 8.0, boxes).any()
    assert missed_at_8 > 0
    with pytest.raises(PlannerInputError, match="grid step ds"):
        build_grid(EGO, _predicted((), lanes), lanes, 300.0, 0.0, cfg, safety, geo)
