"""The traffic FMU's pythonfmu slave (signals: :mod:`testbench.fmi.traffic`).

This module runs inside the FMU only (:func:`testbench.fmi.traffic.build_traffic_fmu` packs
it): its first import is the bootstrap that puts the recorded environment on ``sys.path``
when the project is not importable (:mod:`testbench.fmi.environment`), which exists in the
FMU's resources folder only.
"""

from pathlib import Path

import testbench_fmu_environment

testbench_fmu_environment.ensure(Path(__file__).parent)

# the project's modules only now: the environment is in place
from pythonfmu import DefaultExperiment, Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Real, String

from testbench.fmi.packaging import read_options
from testbench.fmi.slave_support import guarded
from testbench.fmi.traffic import (
    EGO_INPUTS,
    TARGET_FIELDS,
    EgoShape,
    TrafficStepper,
    load_traffic_scenario,
    target_variable,
)


class TestbenchTraffic(Fmi2Slave):
    """The scenario's targets, stepped from the ego's state (module docstring of
    :mod:`testbench.fmi.traffic`)."""

    author = "frenet-mpc-testbench"
    description = "The targets of a testbench scenario, stepped from the ego's state"

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)
        options = read_options(str(self.resources))
        self.scenario_file = str(options["scenario_file"])
        self.traffic = str(options["traffic"])
        self.ego_length = float(options["ego_length"])
        self.ego_width = float(options["ego_width"])
        self.ego_centre_offset = float(options["ego_centre_offset"])
        self.max_targets = int(options["max_targets"])
        self.default_experiment = DefaultExperiment(start_time=0.0,
                                                    step_size=float(options["step_size"]))
        self.ego = dict.fromkeys(EGO_INPUTS, 0.0)
        self.ego_s = 0.0
        self.values = [(0.0,) * len(TARGET_FIELDS)] * self.max_targets
        self.stepper: TrafficStepper | None = None
        for name in ("scenario_file", "traffic"):
            self.register_variable(String(name, causality=Fmi2Causality.parameter,
                                          variability=Fmi2Variability.fixed))
        for name in ("ego_length", "ego_width", "ego_centre_offset"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        for name in EGO_INPUTS:
            self.register_variable(Real(
                name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                getter=lambda name=name: self.ego[name],
                setter=lambda value, name=name: self.ego.__setitem__(name, value)))
        self.register_variable(Real("ego_s", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous))
        for slot in range(self.max_targets):
            for j, field in enumerate(TARGET_FIELDS):
                self.register_variable(Real(
                    target_variable(slot, field), causality=Fmi2Causality.output,
                    variability=Fmi2Variability.continuous,
                    getter=lambda slot=slot, j=j: self.values[slot][j]))

    @guarded
    def exit_initialization_mode(self) -> None:
        """Read and validate the scenario, place the targets at t = 0 and the ego on the
        road; a bad scenario logs its ``file: key: expectation`` and fails."""
        try:
            scenario = load_traffic_scenario(self.scenario_file, self.traffic)
            self.stepper = TrafficStepper(
                scenario, EgoShape(self.ego_length, self.ego_width, self.ego_centre_offset),
                self.max_targets)
        except ValueError as exc:  # ScenarioError, a bad mode, too many targets
            self.log(str(exc), status=Fmi2Status.error)
            raise
        self.ego_s = self.stepper.locate(self.ego["x"], self.ego["y"])
        self.values = self.stepper.slots()

    @guarded
    def do_step(self, current_time: float, step_size: float) -> bool:
        """Advance the targets by ``step_size`` with the ego's inputs held."""
        assert self.stepper is not None, "do_step before initialisation"
        ego = self.ego
        self.stepper.advance(current_time, step_size, ego["x"], ego["y"], ego["yaw"],
                             ego["vx"])
        self.ego_s = self.stepper.ego_s
        self.values = self.stepper.slots()
        return True
