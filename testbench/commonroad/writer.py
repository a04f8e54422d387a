"""A scenario's road, ego and targets' driven trajectories as a CommonRoad 2020a XML file.

* Road: one lanelet per lane over the whole reference line (:data:`VERTEX_SPACING` m between
  vertices), neighbours linked as same-direction adjacent lanelets.
* Planning problem: the ego's initial state; the goal is the scenario's last time step with
  the set speed as the centre of a +-:data:`GOAL_SPEED_BAND` speed interval (so reading the
  file back gives the same set speed and duration).
* Obstacles: each target as a dynamic obstacle with a rectangle of its footprint and its
  trajectory every :data:`DT` s: the centre, heading and speed (finite differences of the
  driven positions). Target ids become obstacle ids ``1000 + k`` in target order.

The trajectories come from a run folder's ``targets.csv`` (what the targets really drove,
lane changes triggered by the ego's gap included) or, for a scenario alone, from the
targets simulated against a nominal ego that holds its start lane at its set speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from commonroad.common.common_lanelet import LaneletType, LineMarking
from commonroad.common.common_scenario import Location
from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
from commonroad.common.util import FileFormat, Interval
from commonroad.geometry.obstacle_shapes.rect_obstacle_shape import RectObstacleShape
from commonroad.planning.goal import GoalRegion
from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
from commonroad.prediction.prediction import TrajectoryPrediction
from commonroad.scenario.lanelet import Lanelet
from commonroad.scenario.obstacle import DynamicObstacle, ObstacleType
from commonroad.scenario.scenario import Scenario as CrScenario
from commonroad.scenario.scenario import ScenarioID, Tag
from commonroad.scenario.state import CustomState, InitialState, KSState
from commonroad.scenario.trajectory import Trajectory

from planner.records import FloatArray
from testbench.scenario import Scenario, ScenarioError, load
from testbench.scenario.road import Road
from testbench.scenario.traffic import Traffic
from testbench.sim.runfolder import TARGET_COLUMNS, TARGETS_CSV, read_csv, read_run_json

DT = 0.1  # [s] time step of the written scenario
VERTEX_SPACING = 2.0  # [m]
GOAL_SPEED_BAND = 1.0  # [m/s]
OBSTACLE_ID0 = 1000
PLANNING_PROBLEM_ID = 9000


@dataclass(frozen=True, eq=False)
class DrivenTrajectory:
    """One target's driven motion sampled every :data:`DT` s from t = 0."""

    id: str
    x: FloatArray
    y: FloatArray
    yaw: FloatArray
    speed: FloatArray
    length: float
    width: float


def _sampled(tid: str, t: FloatArray, x: FloatArray, y: FloatArray, yaw: FloatArray,
             length: float, width: float) -> DrivenTrajectory:
    """Speeds from the positions at the logged rate, then every :data:`DT` s."""
    speed = np.hypot(np.gradient(x, t), np.gradient(y, t))
    every = max(1, round(DT / float(np.median(np.diff(t)))))
    pick = slice(None, None, every)
    return DrivenTrajectory(tid, x[pick], y[pick], yaw[pick], speed[pick], length, width)


def simulated_trajectories(scenario: Scenario) -> list[DrivenTrajectory]:
    """The targets driven for the scenario's duration against the nominal ego (module
    docstring), logged at the controller rate."""
    road = scenario.road()
    traffic = Traffic(scenario.targets, road)
    dt = 1.0 / scenario.rates.controller_hz
    n = round(scenario.duration / dt)
    log = np.empty((n + 1, len(traffic.targets), 3))
    for k in range(n + 1):
        log[k] = [(tg.x, tg.y, tg.yaw) for tg in traffic.targets]
        traffic.step(k * dt, dt, scenario.ego.s0 + scenario.ego.set_speed * k * dt)
    t = dt * np.arange(n + 1)
    return [_sampled(tg.spec.id, t, log[:, j, 0], log[:, j, 1], log[:, j, 2], tg.spec.length,
                     tg.spec.width) for j, tg in enumerate(traffic.targets)]


def run_trajectories(targets: dict[str, dict[str, FloatArray]]) -> list[DrivenTrajectory]:
    """Trajectories from a run folder's ``targets.csv`` columns, grouped by target id."""
    return [_sampled(tid, c["t"], c["x"], c["y"], c["yaw"], float(c["length"][0]),
                     float(c["width"][0])) for tid, c in targets.items()]


def _lanelets(road: Road) -> list[Lanelet]:
    n = max(2, math.ceil(road.length / VERTEX_SPACING) + 1)
    s = np.linspace(0.0, road.length, n)
    out = []
    for i, lane in enumerate(road.lane_list):
        def line(l: float) -> np.ndarray:
            return np.column_stack(road.to_cartesian(s, np.full(n, l)))

        out.append(Lanelet(
            left_vertices=line(lane.edges[1]),
            center_vertices=line(lane.center),
            right_vertices=line(lane.edges[0]),
            lanelet_id=i + 1,
            adjacent_left=i + 2 if i + 1 < road.n_lanes else None,
            adjacent_left_same_direction=True if i + 1 < road.n_lanes else None,
            adjacent_right=i if i > 0 else None,
            adjacent_right_same_direction=True if i > 0 else None,
            line_marking_left_vertices=(LineMarking.DASHED if i + 1 < road.n_lanes
                                        else LineMarking.SOLID),
            line_marking_right_vertices=LineMarking.DASHED if i > 0 else LineMarking.SOLID,
            lanelet_type={LaneletType.HIGHWAY},
        ))
    return out


def _obstacle(k: int, traj: DrivenTrajectory) -> DynamicObstacle:
    shape = RectObstacleShape(width=traj.width, length=traj.length)
    states = [KSState(time_step=i, position=np.array([traj.x[i], traj.y[i]]),
                      orientation=float(traj.yaw[i]), velocity=float(traj.speed[i]),
                      steering_angle=0.0)
              for i in range(traj.x.size)]
    initial = InitialState(time_step=0, position=states[0].position,
                           orientation=states[0].orientation, velocity=states[0].velocity,
                           acceleration=0.0, yaw_rate=0.0, slip_angle=0.0)
    prediction = TrajectoryPrediction(Trajectory(1, states[1:]), shape) if len(states) > 1 \
        else None
    return DynamicObstacle(OBSTACLE_ID0 + k, ObstacleType.CAR, shape, initial, prediction)


def write_commonroad(scenario: Scenario, trajectories: list[DrivenTrajectory], out: Path) -> Path:
    """Write ``scenario`` with the targets' ``trajectories`` to ``out`` (CommonRoad XML)."""
    road = scenario.road()
    map_name = "".join(ch for ch in scenario.name.title() if ch.isalnum()) or "Testbench"
    cr = CrScenario(dt=DT, scenario_id=ScenarioID(country_id="ZAM", map_name=map_name))
    for lanelet in _lanelets(road):
        cr.add_objects(lanelet)
    for k, traj in enumerate(trajectories):
        cr.add_objects(_obstacle(k, traj))
    ego = scenario.ego
    start = scenario.initial_state(road)
    initial = InitialState(time_step=0, position=np.array([start.x0, start.y0]),
                           orientation=start.yaw0, velocity=start.vx0,
                           acceleration=0.0, yaw_rate=0.0, slip_angle=0.0)
    last = round(scenario.duration / DT)
    goal = GoalRegion([CustomState(
        time_step=Interval(last, last),
        velocity=Interval(ego.set_speed - GOAL_SPEED_BAND, ego.set_speed + GOAL_SPEED_BAND))])
    problems = PlanningProblemSet([PlanningProblem(PLANNING_PROBLEM_ID, initial, goal)])
    out.parent.mkdir(parents=True, exist_ok=True)
    CommonRoadFileWriter(cr, problems, author="frenet-mpc-testbench", affiliation="",
                         source=f"testbench export of {scenario.path.name}",
                         tags={Tag.HIGHWAY, Tag.MULTI_LANE, Tag.SIMULATED},
                         location=Location(), decimal_precision=6,
                         file_format=FileFormat.XML).write_to_file(
        str(out), OverwriteExistingFile.ALWAYS)
    return out


def export_commonroad(source: str, out: Path) -> Path:
    """Export ``source`` (a TOML scenario by name or path, or a run folder of one) to ``out``.

    Raises :class:`ScenarioError` or :class:`~testbench.sim.runfolder.RunFolderError` for bad
    input, before anything is written.
    """
    path = Path(source)
    if path.is_dir():
        info = read_run_json(path)
        scenario = load(str(info["config"]["scenario"]["file"]))
        columns = read_csv(path / TARGETS_CSV, TARGET_COLUMNS)
        ids = columns["id"].astype(str)
        by_id = {tid: {k: v[ids == tid] for k, v in columns.items() if k != "id"}
                 for tid in dict.fromkeys(ids)}
        trajectories = run_trajectories(by_id)
    else:
        scenario = load(source)
        trajectories = simulated_trajectories(scenario)
    if scenario.lane_list is not None:
        raise ScenarioError(str(scenario.path), "road", "a TOML scenario's road; this one "
                                                        "was read from a CommonRoad file")
    return write_commonroad(scenario, trajectories, out)
