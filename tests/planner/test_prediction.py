"""Target prediction shared by both planners (planner.obstacles), on hand-computed cases."""

import numpy as np

from planner.config import PredictionConfig
from planner.obstacles import Prediction, boxes_along_path, destination_l
from planner.records import EgoFrenetState, LaneLayout, ObstacleTrack

LANES = LaneLayout.uniform(3, 3.5, 0)  # lane centres 0, 3.5, 7
CONFIG = PredictionConfig(lane_change_speed=0.05, lane_change_time=4.0)


def _track(l, vl, vs=20.0, s=100.0):
    return ObstacleTrack("t", s=s, l=l, length=4.0, width=2.0, vs=vs, vl=vl)


def test_destination_is_the_next_lane_centre_in_the_direction_of_motion():
    cases = [(1.0, 1.0, 3.5), (3.5, -0.5, 0.0), (7.0, 0.3, 7.0), (3.2, 0.0, 3.2),
             (3.4999, 0.01, 3.5), (-0.5, -0.2, -0.5)]
    for l, vl, goal in cases:
        assert destination_l(l, vl, LANES) == goal


def test_a_target_changing_lanes_is_predicted_into_its_destination_lane():
    tracks = (
        _track(1.0, 1.0),  # 1 m/s from 1 m: faster than 2.5 m in 4 s; in lane 1 after 2.5 s
        _track(3.5, -0.1),  # just leaving the middle lane: at least 3.5 m in 4 s, 0.875 m/s
        _track(7.0, 0.3),  # moving left in the leftmost lane: no centre that way, keeps l
        _track(3.2, 0.04),  # below 0.05 m/s: not a lane change, keeps l
    )
    t = np.array([0.0, 1.0, 2.5, 4.0, 10.0])
    s_c, l_c = Prediction.of(tracks, LANES, CONFIG).centres(t)
    np.testing.assert_allclose(s_c, np.tile(100.0 + 20.0 * t, (4, 1)))
    np.testing.assert_allclose(l_c[0], [1.0, 2.0, 3.5, 3.5, 3.5])  # not 11 m at 10 s
    np.testing.assert_allclose(l_c[1], [3.5, 2.625, 1.3125, 0.0, 0.0])
    np.testing.assert_allclose(l_c[2], 7.0)
    np.testing.assert_allclose(l_c[3], 3.2)


def test_box_at_arrival_time_uses_the_prediction():
    # ego at s = 0, 25 m/s: it reaches s = 25 / 100 m after 1 / 4 s; a cut-in at 2 m/s
    ego = EgoFrenetState(s=0.0, l=7.0, dl=0.0, ddl=0.0, speed=25.0)
    cut_in = _track(0.5, 2.0, vs=20.0, s=30.0)
    box = boxes_along_path(Prediction.of((cut_in,), LANES, CONFIG), np.array([0.0, 25.0, 100.0]),
                           ego, 1.0, 0.5)
    # t = 0, 1, 4 s: l = 0.5, 2.5, 3.5 (clamped; 8.5 at constant lateral velocity)
    np.testing.assert_allclose(box.l_max[0], np.array([0.5, 2.5, 3.5]) + 1.0 + 0.5)
    np.testing.assert_allclose(box.s_min[0], np.array([30.0, 50.0, 110.0]) - 2.0 - 1.0)
