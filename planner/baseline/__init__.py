"""The "previous study" baseline: Apollo-style DP path + piecewise-jerk path QP."""

from planner.baseline.config import BaselineConfig
from planner.baseline.planner import BaselinePlanner

__all__ = ["BaselineConfig", "BaselinePlanner"]
