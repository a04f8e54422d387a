"""The closed loop: the co-simulation of traffic, planner, driver and vehicle, and what it logs.

* :mod:`.cosim`: the multi-rate loop (the world's side) and its :class:`~.cosim.SimResult`;
* :mod:`.ego_controller`: the ego's side, planner and driver, one ``step`` a controller period
  (the planner FMU runs the same object);
* :mod:`.referee`: the world's verdicts each step (contact, then the monitors);
* :mod:`.collision`: oriented-rectangle footprints and their overlap;
* :mod:`.monitors`: the end-of-run checks (off-road, loss of control, goal);
* :mod:`.planner_guard`: the wrapper that replaces a planner's failed cycle by a safe plan;
* :mod:`.runfolder`: the run folder's on-disk format (docs/design.md, "Run folder").

Layer 4 of ``testbench`` (docs/design.md, "Layers of testbench/"): it imports the driver, the
scenario and the config layers, :mod:`planner` and :mod:`vehicle`; never the measures.
"""
