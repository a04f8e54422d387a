"""Small CommonRoad scenarios written with commonroad-io's own writer from analytic
geometry (not through the testbench's road code), for the import tests."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from commonroad.common.common_lanelet import LaneletType
from commonroad.common.common_scenario import Location
from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
from commonroad.common.util import FileFormat, Interval
from commonroad.geometry.obstacle_shapes.rect_obstacle_shape import RectObstacleShape
from commonroad.planning.goal import GoalRegion
from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
from commonroad.prediction.prediction import TrajectoryPrediction
from commonroad.scenario.lanelet import Lanelet
from commonroad.scenario.obstacle import DynamicObstacle, ObstacleType
from commonroad.scenario.scenario import Scenario, ScenarioID, Tag
from commonroad.scenario.state import CustomState, InitialState, KSState
from commonroad.scenario.trajectory import Trajectory


@dataclass
class LaneletSpec:
    """Centre line (n, 2), half width, and links (ids)."""

    id: int
    center: np.ndarray
    left_normal: np.ndarray  # (n, 2) unit normals to the left
    half_width: float = 1.75
    left: int | None = None
    right: int | None = None
    successor: list[int] = field(default_factory=list)
    predecessor: list[int] = field(default_factory=list)


@dataclass
class ObstacleSpec:
    """A car's centre, heading and speed at every time step from 0."""

    id: int
    xy: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    length: float = 4.9
    width: float = 1.9


def write(path, lanelets, obstacles, ego_xy, ego_yaw, ego_speed, set_speed, last_step,
          dt=0.1):
    scenario = Scenario(dt=dt, scenario_id=ScenarioID(country_id="ZAM", map_name="Test"))
    for spec in lanelets:
        offset = spec.left_normal * spec.half_width
        scenario.add_objects(Lanelet(
            left_vertices=spec.center + offset, center_vertices=spec.center,
            right_vertices=spec.center - offset, lanelet_id=spec.id,
            predecessor=spec.predecessor, successor=spec.successor,
            adjacent_left=spec.left, adjacent_left_same_direction=True if spec.left else None,
            adjacent_right=spec.right,
            adjacent_right_same_direction=True if spec.right else None,
            lanelet_type={LaneletType.HIGHWAY}))
    for o in obstacles:
        shape = RectObstacleShape(width=o.width, length=o.length)
        states = [KSState(time_step=k, position=o.xy[k], orientation=float(o.yaw[k]),
                          velocity=float(o.speed[k]), steering_angle=0.0)
                  for k in range(len(o.xy))]
        initial = InitialState(time_step=0, position=o.xy[0], orientation=float(o.yaw[0]),
                               velocity=float(o.speed[0]), acceleration=0.0, yaw_rate=0.0,
                               slip_angle=0.0)
        scenario.add_objects(DynamicObstacle(o.id, ObstacleType.CAR, shape, initial,
                                             TrajectoryPrediction(Trajectory(1, states[1:]),
                                                                  shape)))
    initial = InitialState(time_step=0, position=np.asarray(ego_xy, dtype=float),
                           orientation=ego_yaw, velocity=ego_speed, acceleration=0.0,
                           yaw_rate=0.0, slip_angle=0.0)
    goal = GoalRegion([CustomState(time_step=Interval(last_step, last_step),
                                   velocity=Interval(set_speed - 1.0, set_speed + 1.0))])
    problems = PlanningProblemSet([PlanningProblem(9000, initial, goal)])
    CommonRoadFileWriter(scenario, problems, author="tests", affiliation="", source="tests",
                         tags={Tag.HIGHWAY}, location=Location(), decimal_precision=6,
                         file_format=FileFormat.XML).write_to_file(
        str(path), OverwriteExistingFile.ALWAYS)
    return path
