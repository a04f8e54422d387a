"""The planner FMU's pythonfmu slave (signals: :mod:`testbench.fmi.planner`).

This module runs inside the FMU only (:func:`testbench.fmi.planner.build_planner_fmu` packs
it): its first import is the bootstrap that puts the recorded environment on ``sys.path``
when the project is not importable (:mod:`testbench.fmi.environment`), which exists in the
FMU's resources folder only.
"""

from pathlib import Path

import testbench_fmu_environment

testbench_fmu_environment.ensure(Path(__file__).parent)

# the project's modules only now: the environment is in place
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Integer, Real, String

from testbench.fmi.packaging import read_options
from testbench.fmi.planner import (
    COMMANDS,
    DIAGNOSTICS,
    GEOMETRY,
    TARGET_INPUTS,
    VEHICLE_OUTPUTS,
    PlannerBuild,
    PlannerStepper,
    default_geometry,
    path_output,
    planner_scenario,
    target_input,
)
from testbench.fmi.slave_support import controller_steps, guarded
from vehicle.interface import VehicleGeometry, VehicleOutputs


class TestbenchPlanner(Fmi2Slave):
    """A planner and the testbench's driver (module docstring of :mod:`testbench.fmi.planner`)."""

    author = "frenet-mpc-testbench"
    description = "A testbench planner with its driver: vehicle outputs and targets in, " \
                  "steering and pedals out"

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)
        options = read_options(str(self.resources))
        self.build = PlannerBuild(
            planner=str(options["planner"]), planner_profile=str(options["planner_profile"]),
            controller=str(options["controller"]), max_targets=int(options["max_targets"]),
            path_points=int(options["path_points"]))
        self.scenario_file = ""
        self.record_file = ""
        self.planner_profile = self.build.planner_profile
        self.set_speed = 0.0
        geometry = default_geometry()
        self.geometry = {name: float(getattr(geometry, name)) for name in GEOMETRY}
        self.ego = dict.fromkeys(VEHICLE_OUTPUTS, 0.0)
        self.slots = [[0.0] * len(TARGET_INPUTS) for _ in range(self.build.max_targets)]
        self.commands = (0.0, 0.0, 0.0)
        self.diagnostics = (0.0,) * len(DIAGNOSTICS)
        self.points = [(0.0, 0.0)] * self.build.path_points
        self.plan_status = 0
        self.plan_time = 0.0
        self.stepper: PlannerStepper | None = None
        self._warned = False
        fixed = {"causality": Fmi2Causality.parameter, "variability": Fmi2Variability.fixed}
        for name in ("scenario_file", "planner_profile", "record_file"):
            self.register_variable(String(name, **fixed))
        self.register_variable(Real("set_speed", **fixed))
        for name in GEOMETRY:
            self.register_variable(Real(
                name, **fixed, getter=lambda name=name: self.geometry[name],
                setter=lambda value, name=name: self.geometry.__setitem__(name, value)))
        inputs = {"causality": Fmi2Causality.input, "variability": Fmi2Variability.continuous}
        for name in VEHICLE_OUTPUTS:
            self.register_variable(Real(
                name, **inputs, getter=lambda name=name: self.ego[name],
                setter=lambda value, name=name: self.ego.__setitem__(name, value)))
        for slot in range(self.build.max_targets):
            for j, field in enumerate(TARGET_INPUTS):
                self.register_variable(Real(
                    target_input(slot, field), **inputs,
                    getter=lambda slot=slot, j=j: self.slots[slot][j],
                    setter=lambda value, slot=slot, j=j: self.slots[slot].__setitem__(j, value)))
        outputs = {"causality": Fmi2Causality.output, "variability": Fmi2Variability.continuous}
        for i, name in enumerate(COMMANDS):
            self.register_variable(Real(name, **outputs, getter=lambda i=i: self.commands[i]))
        self.register_variable(Integer("plan_status", causality=Fmi2Causality.output,
                                       variability=Fmi2Variability.discrete))
        self.register_variable(Real("plan_time", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.discrete))
        for k in range(self.build.path_points):
            for j, axis in enumerate(("x", "y")):
                self.register_variable(Real(path_output(k, axis), **outputs,
                                            getter=lambda k=k, j=j: self.points[k][j]))
        for i, name in enumerate(DIAGNOSTICS):
            self.register_variable(Real(name, **outputs,
                                        getter=lambda i=i: self.diagnostics[i]))

    @guarded
    def exit_initialization_mode(self) -> None:
        """Read and validate the scenario and build the planner and driver; a bad scenario
        or profile logs its ``file: key: expectation`` and fails."""
        try:
            scenario = planner_scenario(self.scenario_file, self.planner_profile,
                                        self.set_speed)
            self.stepper = PlannerStepper(scenario, self.build,
                                          VehicleGeometry(**self.geometry))
        except ValueError as exc:  # ScenarioError, a bad geometry
            self.log(str(exc), status=Fmi2Status.error)
            raise

    @guarded
    def do_step(self, current_time: float, step_size: float) -> bool:
        """Run the controller steps of this communication step on the inputs held."""
        stepper = self.stepper
        assert stepper is not None, "do_step before initialisation"
        out = VehicleOutputs(**self.ego)
        k0 = round(current_time / stepper.dt)
        for k in range(controller_steps(step_size, stepper.dt)):
            inputs = stepper.step((k0 + k) * stepper.dt, out, self.slots)
        if stepper.degraded and not self._warned:
            self.log(f"t = {current_time:.3f} s: vehicle output {out.first_non_finite()} is "
                     "not finite; holding the steering and braking", status=Fmi2Status.warning)
        self._warned = stepper.degraded
        self.commands = (inputs.steering_wheel_angle, inputs.accel_pedal, inputs.brake_pedal)
        self.plan_status, self.plan_time = stepper.plan_status(), stepper.plan_time()
        self.points = stepper.path()
        self.diagnostics = stepper.diagnostics()
        return True

    @guarded
    def terminate(self) -> None:
        """Write the planning cycles to ``record_file`` when one is set."""
        if self.record_file and self.stepper is not None:
            self.stepper.record(Path(self.record_file))
