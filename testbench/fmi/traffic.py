"""The traffic FMU: a scenario's targets as an FMI 2.0 co-simulation FMU.

:class:`TrafficStepper` is what the FMU's slave (:mod:`testbench.fmi.traffic_slave`) runs:
:class:`testbench.scenario.traffic.Traffic` stepped exactly as the built-in loop
(:mod:`testbench.sim.cosim`) steps it, from the ego's state in the vehicle interface's names;
:func:`build_traffic_fmu` packs the slave with :func:`testbench.fmi.packaging.build_python_fmu`
(``testbench fmu build-traffic``).

Signals (SI units; the ego's pose in the world frame, its ``vx`` in the body frame at the
centre of gravity, as the vehicle's outputs):

Parameters (fixed; start values from the build, :func:`build_traffic_fmu`):

* ``scenario_file`` (String): a shipped scenario name or a ``.toml`` / CommonRoad ``.xml``
  file, read with the normal validation when initialisation ends;
* ``traffic`` (String): ``replay``, ``reactive`` or empty (the scenario's ``traffic`` key);
* ``ego_length``, ``ego_width``, ``ego_centre_offset`` (Real): the ego's footprint, its
  centre ``ego_centre_offset`` ahead of the centre of gravity along the heading
  (``0.5 * (cg_to_front - cg_to_rear)``); defaults: the shipped vehicle's.

Inputs (Real): ``x``, ``y``, ``yaw``, ``vx``, the ego's state at the start of each step.

Outputs (Real):

* ``ego_s``: the ego's station (``road.locate`` from the station of the previous step, as
  the loop finds it): after initialisation that of the initial inputs, after a step that of
  the inputs the step held;
* ``target[i].x``, ``.y``, ``.yaw``: target ``i``'s centre and heading, world frame;
* ``target[i].vx``, ``.vy``: its velocity in its body frame, ``vx`` along its heading and
  ``vy`` to its left: the world velocity, ``vs * (1 - k l)`` along the road (``k`` the
  road's curvature at the target's station) and ``vl`` across it, rotated by the target's
  heading relative to the road (its speed is ``hypot(vs * (1 - k l), vl)``, as the loop's
  collision verdict has it; ``vy`` is 0 up to rounding for the shipped target models, which
  head along their velocity);
* ``target[i].s``, ``.l``, ``.vs``, ``.vl``: its Frenet state, as the planner's
  ``ObstacleTrack``;
* ``target[i].length``, ``.width``: its footprint;
* ``target[i].valid``: 1 when slot ``i`` holds a target in the scene, else 0 (and every
  other value of the slot 0).

Slot ``i`` is the scenario's ``i``-th target (its order in ``Traffic.targets``); a scenario
with more targets than slots is refused at initialisation.

Timing: one communication step of ``h`` runs ``round(h / dt)`` steps of the traffic, ``dt``
the scenario's controller period (``1 / rates.controller_hz``); ``h`` must be a whole
multiple of ``dt``. Step ``k`` starts at ``t = k * dt`` (``k`` from the master's time, so
the traffic sees the same times as the built-in loop) and holds the ego's inputs, as the
built-in loop holds the ego's state of the step's start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from testbench.fmi.packaging import build_python_fmu
from testbench.fmi.slave_support import controller_steps
from testbench.scenario import Scenario, load, shipped
from testbench.scenario.traffic import TRAFFIC_MODES, MovingBox, Traffic
from vehicle.interface import VehicleGeometry
from vehicle.params import BMW5

SLAVE_SOURCE = Path(__file__).with_name("traffic_slave.py")
DEFAULT_MAX_TARGETS = 32
TARGET_FIELDS = ("x", "y", "yaw", "vx", "vy", "s", "l", "vs", "vl", "length", "width",
                 "valid")
"""The outputs of one target slot, ``target[i].<field>``."""
EGO_INPUTS = ("x", "y", "yaw", "vx")


def target_variable(slot: int, field: str) -> str:
    """The FMU variable of ``field`` of target slot ``slot`` (FMI structured naming)."""
    return f"target[{slot}].{field}"


@dataclass(frozen=True)
class EgoShape:
    """The ego's footprint as the traffic sees it [m]: ``length``, ``width``, and its centre
    ``centre_offset`` ahead of the centre of gravity."""

    length: float
    width: float
    centre_offset: float


def ego_shape(geometry: VehicleGeometry) -> EgoShape:
    """The footprint of a vehicle of ``geometry`` as the traffic sees it."""
    return EgoShape(geometry.cg_to_front + geometry.cg_to_rear, geometry.width,
                    0.5 * (geometry.cg_to_front - geometry.cg_to_rear))


def default_ego_shape() -> EgoShape:
    """The shipped vehicle's footprint."""
    return ego_shape(BMW5.geometry())


def load_traffic_scenario(scenario_file: str, traffic: str) -> Scenario:
    """The scenario of ``scenario_file`` (validated as ``testbench run`` does) with traffic
    mode ``traffic`` (empty: the scenario's own)."""
    scenario = load(scenario_file)
    if traffic == "":
        return scenario
    if traffic not in TRAFFIC_MODES:
        raise ValueError(f"traffic: expected one of {', '.join(TRAFFIC_MODES)} or empty, "
                         f"got {traffic!r}")
    return replace(scenario, traffic=traffic)


class TrafficStepper:
    """A scenario's :class:`~testbench.scenario.traffic.Traffic` stepped from the ego's
    state, as :meth:`testbench.sim.cosim.CoSimulation.run` steps it (module docstring)."""

    def __init__(self, scenario: Scenario, ego: EgoShape, max_targets: int) -> None:
        self.road = scenario.road()
        self.traffic = Traffic(scenario.targets, self.road, scenario.traffic)
        if len(self.traffic.targets) > max_targets:
            raise ValueError(f"the scenario has {len(self.traffic.targets)} targets; this FMU "
                             f"has {max_targets} target slots")
        self.ego = ego
        self.dt = 1.0 / scenario.rates.controller_hz
        self.ego_s = scenario.ego.s0  # the loop's first hint
        self.max_targets = max_targets

    def locate(self, x: float, y: float) -> float:
        """The ego's station at (``x``, ``y``), found from the station of the last step."""
        return self.road.locate(x, y, self.ego_s)[0]

    def advance(self, t0: float, h: float, x: float, y: float, yaw: float, vx: float) -> None:
        """Advance from ``t0`` by ``h`` (a whole number of periods ``dt``) with the ego at
        (``x``, ``y``, ``yaw``) rolling at ``vx``."""
        n = controller_steps(h, self.dt)
        k0 = round(t0 / self.dt)
        s = self.ego_s = self.locate(x, y)
        c = self.ego.centre_offset
        box = MovingBox(x + c * math.cos(yaw), y + c * math.sin(yaw), yaw, self.ego.length,
                        self.ego.width, vx)
        for k in range(k0, k0 + n):
            self.traffic.step(k * self.dt, self.dt, s, box)

    def slots(self) -> list[tuple[float, ...]]:
        """Every slot's values in :data:`TARGET_FIELDS` order (zeros for an empty slot)."""
        empty = (0.0,) * len(TARGET_FIELDS)
        rows = [empty] * self.max_targets
        for i, target in enumerate(self.traffic.targets):
            if not target.present:
                continue
            _, _, th, k, _ = self.road.pose_at(target.s)
            along, across = target.vs * (1.0 - k * target.l), target.vl
            psi = target.yaw - th
            rows[i] = (target.x, target.y, target.yaw,
                       along * math.cos(psi) + across * math.sin(psi),
                       -along * math.sin(psi) + across * math.cos(psi),
                       target.s, target.l, target.vs, target.vl,
                       target.spec.length, target.spec.width, 1.0)
        return rows


def build_traffic_fmu(out_path: Path, scenario: str = "scenario1", traffic: str = "",
                      max_targets: int = DEFAULT_MAX_TARGETS, force: bool = False) -> Path:
    """Build (or reuse) the traffic FMU at ``out_path``: ``max_targets`` target slots, and
    the start values of ``scenario_file`` (``scenario``: a shipped name, else a file, stored
    as an absolute path) and ``traffic``, and the scenario's controller period as the default
    experiment's step size. The scenario is validated now (a bad one raises
    :class:`~testbench.scenario.ScenarioError`) and read again when the FMU initialises."""
    if max_targets < 1:
        raise ValueError(f"--max-targets: expected at least 1, got {max_targets}")
    loaded = load_traffic_scenario(scenario, traffic)
    if len(loaded.targets) > max_targets:
        raise ValueError(f"{scenario}: the scenario has {len(loaded.targets)} targets; expected "
                         f"--max-targets >= {len(loaded.targets)}, got {max_targets}")
    rates = loaded.rates
    start = scenario if scenario in shipped() else str(Path(scenario).resolve())
    ego = default_ego_shape()
    options = {"max_targets": max_targets, "scenario_file": start, "traffic": traffic,
               "ego_length": ego.length, "ego_width": ego.width,
               "ego_centre_offset": ego.centre_offset, "step_size": 1.0 / rates.controller_hz}
    return build_python_fmu(SLAVE_SOURCE, out_path, options=options, force=force)
