"""Scenario sweeps with verdicts, executed on Dask distributed (docs/sweeps.md).

Modules, in the order a sweep flows through them:

* :mod:`~testbench.sweep.spec`: the sweep file -> :class:`~testbench.sweep.spec.SweepSpec`;
* :mod:`~testbench.sweep.keys`, :mod:`~testbench.sweep.distributions`: dotted keys and
  parameter distributions;
* :mod:`~testbench.sweep.runs`: :func:`~testbench.sweep.runs.resolve` -> the validated
  :class:`~testbench.sweep.runs.RunSpec` list;
* :mod:`~testbench.sweep.task`: one run on a worker (plain function);
* :mod:`~testbench.sweep.cluster`: the one module that talks to Dask,
  :func:`~testbench.sweep.cluster.execute_runs`;
* :mod:`~testbench.sweep.criteria`, :mod:`~testbench.sweep.results`: verdicts, the results
  table and summary.md;
* :mod:`~testbench.sweep.command`: ``testbench sweep`` / ``sweep-report`` end to end.
"""
