"""The planner FMU: a planner and the driver of ``testbench run`` as an FMI 2.0 co-simulation FMU.

:class:`PlannerStepper` is what the FMU's slave (:mod:`testbench.fmi.planner_slave`) runs:
the :class:`testbench.sim.ego_controller.EgoController` that the built-in loop calls (planning
cycle, minimal risk, gap keeping, steering and pedals), fed with the vehicle's outputs and the
targets as a master hands them over (:class:`testbench.scenario.traffic.SeenTarget`).
:func:`build_planner_fmu` packs the slave with :func:`testbench.fmi.packaging.build_python_fmu`
(``testbench fmu build-planner``).

Signals (SI units; the vehicle's names are those of the vehicle interface; the README's
"Use the planner in your own simulator" has them as a table):

* parameters: ``scenario_file`` (String: a shipped scenario name or a ``.toml`` /
  CommonRoad ``.xml`` file, the road, lanes, rates, set speed and ``[controller]`` settings,
  read with the normal validation when initialisation ends); ``planner_profile`` (String:
  planner overrides laid over the scenario's, a shipped profile or a profile ``.toml``;
  empty: none); ``record_file`` (String: where the FMU writes its planning cycles when it
  terminates, :func:`read_record`; empty: nowhere); ``set_speed`` (Real [m/s]; 0 or less:
  the scenario's); the vehicle's geometry ``length``, ``width``, ``cg_to_front``,
  ``cg_to_rear``, ``wheelbase``, ``cg_to_front_axle`` (Real [m], defaults the shipped
  vehicle's);
* inputs: the vehicle's outputs ``x``, ``y``, ``yaw``, ``vx``, ``vy``, ``yaw_rate``, ``ax``,
  ``ay``, ``road_wheel_angle``; per target slot ``i``: ``target[i].x``, ``.y``, ``.yaw``
  (centre and heading, world frame), ``.vx``, ``.vy`` (velocity in its body frame: along its
  heading, to its left), ``.length``, ``.width`` and ``.valid`` (1: the slot holds a target;
  0: empty, its other values ignored);
* outputs: the vehicle's inputs ``steering_wheel_angle``, ``accel_pedal``, ``brake_pedal``;
  ``plan_status`` (Integer, :data:`PLAN_STATUS_CODES`, 0 before the first cycle) and
  ``plan_time`` (the last cycle's computing time [s]); ``path[k].x``, ``path[k].y`` (the
  first points of the path the driver follows, world frame, :data:`PATH_SPACING` apart);
  ``s``, ``l``, ``tracking_error``, ``gap_mode``, ``accel_command``, ``minimal_risk`` (the
  ego on the road and the driver's state, as the run folder's ``timeseries.csv``).

Timing: one communication step of ``h`` runs ``round(h / dt)`` controller steps (``dt =
1 / rates.controller_hz`` of the scenario; ``h`` a whole multiple of ``dt``), each with the
inputs of the step's start; every ``controller_hz / planner_hz``-th of them plans. The
outputs after a step are the command the last controller step computed. A master that
exchanges signals at the end of each step (Jacobi stepping, as libcosim does) therefore
applies it one communication step later than the built-in loop does
(:mod:`testbench.fmi.engine`).

Bad inputs never stop the FMU: a non-finite vehicle output makes the driver hold its
steering and brake at the minimal-risk deceleration (the FMU logs a warning once per
episode); a target slot with ``valid = 0``, a non-finite value or an empty footprint is not
in the scene; a planner that raises or returns an unusable plan is replaced by the planner
guard's fallback (:mod:`testbench.sim.planner_guard`).
"""

from __future__ import annotations

import pickle
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from planner.records import PlanStatus
from testbench.fmi.packaging import build_python_fmu
from testbench.run import make_planner
from testbench.scenario import Scenario, load
from testbench.scenario.profiles import load_profile, with_profile
from testbench.scenario.traffic import SeenTarget
from testbench.sim.ego_controller import EgoController, PlanCycle
from testbench.sim.runfolder import PlanSnapshot
from vehicle.interface import VehicleGeometry, VehicleInputs, VehicleOutputs
from vehicle.params import BMW5

SLAVE_SOURCE = Path(__file__).with_name("planner_slave.py")
DEFAULT_MAX_TARGETS = 32
DEFAULT_PATH_POINTS = 20
PATH_SPACING = 2.0  # [m] between the ``path[k]`` outputs
TARGET_INPUTS = ("x", "y", "yaw", "vx", "vy", "length", "width", "valid")
"""The inputs of one target slot, ``target[i].<field>``."""
VEHICLE_OUTPUTS = ("x", "y", "yaw", "vx", "vy", "yaw_rate", "ax", "ay", "road_wheel_angle")
COMMANDS = ("steering_wheel_angle", "accel_pedal", "brake_pedal")
DIAGNOSTICS = ("s", "l", "tracking_error", "gap_mode", "accel_command", "minimal_risk")
GEOMETRY = ("length", "width", "cg_to_front", "cg_to_rear", "wheelbase", "cg_to_front_axle")
PLAN_STATUS_CODES: dict[PlanStatus, int] = {
    PlanStatus.OK: 1, PlanStatus.FALLBACK: 2, PlanStatus.BLOCKED: 3, PlanStatus.ERROR: 4}
"""``plan_status``: 0 before the first cycle, then the cycle's status."""


@dataclass(frozen=True)
class PlannerBuild:
    """What a planner FMU holds: the planner (a registered name or ``package.module:Factory``),
    the default planner profile, the lateral controller and the number of target slots and
    path points."""

    planner: str = "proposed"
    planner_profile: str = ""
    controller: str = "stanley"
    max_targets: int = DEFAULT_MAX_TARGETS
    path_points: int = DEFAULT_PATH_POINTS

    def __post_init__(self) -> None:
        if self.controller not in ("stanley", "pure-pursuit"):
            raise ValueError(f"controller {self.controller!r}: expected stanley or pure-pursuit")
        for name in ("max_targets", "path_points"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} is {getattr(self, name)}; expected at least 1")


def target_input(slot: int, field: str) -> str:
    """The FMU variable of ``field`` of target slot ``slot`` (FMI structured naming)."""
    return f"target[{slot}].{field}"


def path_output(point: int, axis: str) -> str:
    """The FMU variable of coordinate ``axis`` of planned-path point ``point``."""
    return f"path[{point}].{axis}"


def build_planner_fmu(build: PlannerBuild, out_path: Path, force: bool = False) -> Path:
    """Build (or find in the cache) the planner FMU of ``build`` at ``out_path``."""
    from testbench.config.planners import load_factory

    load_factory(build.planner)  # an unknown planner is refused before building
    if build.planner_profile:
        load_profile(build.planner_profile)
    return build_python_fmu(SLAVE_SOURCE, out_path, options={
        "planner": build.planner, "planner_profile": build.planner_profile,
        "controller": build.controller, "max_targets": build.max_targets,
        "path_points": build.path_points}, force=force)


def default_geometry() -> VehicleGeometry:
    """The shipped vehicle's geometry (the FMU's default parameters)."""
    return BMW5.geometry()


def planner_scenario(scenario_file: str, planner_profile: str, set_speed: float) -> Scenario:
    """The scenario of ``scenario_file`` (validated as ``testbench run`` does) with the
    planner profile (empty: none) laid over it and the set speed (0 or less: its own)."""
    scenario = load(scenario_file)
    if planner_profile:
        scenario = with_profile(scenario, load_profile(planner_profile))
    if set_speed > 0.0:
        scenario = replace(scenario, ego=replace(scenario.ego, set_speed=set_speed))
    return scenario


@dataclass(frozen=True, eq=False)
class Record:
    """What a planner FMU writes to its ``record_file``: its planning cycles and their
    snapshots, the run folder's ``plan_times.csv`` and ``plans.npz``."""

    cycles: tuple[PlanCycle, ...]
    snapshots: tuple[PlanSnapshot, ...]


def read_record(path: Path) -> Record:
    """The record a planner FMU of this environment wrote (a pickle: read only files this
    project's FMU wrote)."""
    with path.open("rb") as f:
        record = pickle.load(f)
    if not isinstance(record, Record):
        raise ValueError(f"{path}: not a planner FMU's record")
    return record


class PlannerStepper:
    """The ego's planner and driver of ``scenario`` behind the FMU's signals."""

    def __init__(self, scenario: Scenario, build: PlannerBuild,
                 geometry: VehicleGeometry) -> None:
        planner, _ = make_planner(build.planner, scenario, geometry)
        self.road = road = scenario.road()
        self.controller = EgoController(scenario, planner, geometry, build.controller, road)
        self.targets = [SeenTarget(slot, road) for slot in range(build.max_targets)]
        self.path_points = build.path_points
        self.dt = self.controller.dt
        self.inputs = VehicleInputs(0.0, 0.0, 0.0)
        self._last_speed = scenario.ego.start_speed
        self.degraded = False  # the vehicle's outputs are not finite: braking blind

    def step(self, t: float, out: VehicleOutputs,
             slots: Sequence[Sequence[float]]) -> VehicleInputs:
        """One controller step at ``t`` from the vehicle's outputs ``out`` and the target
        slots (each ``TARGET_INPUTS`` in order)."""
        for target, (x, y, yaw, vx, vy, length, width, valid) in zip(
                self.targets, slots, strict=True):
            target.see(valid > 0.5, x, y, yaw, vx, vy, length, width)
        if out.first_non_finite() is not None:
            self.degraded = True
            self.inputs = self._brake_blind()
            return self.inputs
        self.degraded = False
        self._last_speed = out.vx
        self.inputs = self.controller.step(t, out, self.targets)
        return self.inputs

    def _brake_blind(self) -> VehicleInputs:
        """Hold the steering, brake at the minimal-risk deceleration from the last finite
        speed (the speed controller's own ramp and pedal map, the command as measurement)."""
        speed = self.controller.speed
        decel = self.controller.config.minimal_risk.decel
        self._last_speed = max(self._last_speed - decel * self.dt, 0.0)
        accel, brake = speed.pedals(self._last_speed, speed.command, self.dt, (), decel)
        return VehicleInputs(self.inputs.steering_wheel_angle, accel, brake)

    def record(self, path: Path) -> None:
        """Write every planning cycle (plan and measured time) and its snapshot to ``path``
        (:func:`read_record`)."""
        c = self.controller
        with path.open("wb") as f:
            pickle.dump(Record(tuple(c.cycles), tuple(c.snapshots)), f,
                        protocol=pickle.HIGHEST_PROTOCOL)

    def plan_status(self) -> int:
        """``plan_status`` (:data:`PLAN_STATUS_CODES`)."""
        plan = self.controller.plan
        return 0 if plan is None else PLAN_STATUS_CODES[plan.status]

    def plan_time(self) -> float:
        """The last cycle's computing time [s] (0 before the first)."""
        cycles = self.controller.cycles
        return cycles[-1].wall if cycles else 0.0

    def diagnostics(self) -> tuple[float, ...]:
        """``DIAGNOSTICS`` in order."""
        c = self.controller
        return (c.s, c.l, c.error, float(c.speed.gap_active), c.speed.command,
                float(c.minimal_risk.active))

    def path(self) -> list[tuple[float, float]]:
        """The first ``path_points`` points of the followed path, ``PATH_SPACING`` apart from
        the ego's station (the path's last point repeated where it ends; zeros before the
        first plan)."""
        c = self.controller
        path = c.held if c.held is not None else (c.plan.path if c.plan is not None else None)
        if path is None:
            return [(0.0, 0.0)] * self.path_points
        stations = np.minimum(c.s + PATH_SPACING * np.arange(self.path_points), path.s[-1])
        offsets = np.interp(stations, path.s, path.l)
        x, y = self.road.to_cartesian(stations, offsets)
        return [(float(a), float(b)) for a, b in zip(x, y, strict=True)]

