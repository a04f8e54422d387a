"""The testbench as a system of FMUs that a co-simulation engine runs.

* :mod:`.packaging`: an FMI 2.0 co-simulation FMU from a pythonfmu slave module, cached by
  content, with the building environment recorded (:mod:`.environment`);
* :mod:`.planner` (+ the slave :mod:`.planner_slave`): the planner FMU, a planner and the
  testbench's driver;
* :mod:`.traffic` (+ the slave :mod:`.traffic_slave`): the traffic FMU;
* :mod:`.ssp`: the system as an SSP 1.0 file (typed records, XML, the ``.ssp`` archive);
* :mod:`.libcosim`: the one module that talks to libcosimpy: run a system, observe signals;
* :mod:`.engine`: ``testbench run --engine libcosim`` and ``export --to ssp``: the closed loop
  as vehicle, planner and traffic FMUs, and the run folder from the observed signals.

Layer 7 of ``testbench`` (docs/design.md, "Layers of testbench/").
"""
