"""The planner protocol that the proposed planner and the baseline both satisfy."""

from __future__ import annotations

from typing import Protocol

from planner.records import Plan, PlanningInput


class Planner(Protocol):
    """A path planner: one call per planning cycle.

    Implementations may keep solver workspaces between calls (OSQP's set-up-once /
    update-vectors API) but the returned plan depends only on the input and the configuration:
    same input, same plan (timings aside).
    """

    name: str

    def plan(self, inp: PlanningInput) -> Plan:
        """Plan one cycle. Never raises for an infeasible situation: see ``Plan.status``."""
        ...
