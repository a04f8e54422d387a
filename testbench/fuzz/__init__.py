"""The fuzz campaign (``testbench fuzz``): seeded random highway scenarios that a careful
driver survives by construction (:mod:`testbench.fuzz.generator`), run for every planner and
driver (:mod:`testbench.fuzz.campaign`), and their outcomes counted."""
