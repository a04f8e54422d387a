"""Run metrics of the planned paths: per-cycle figures aggregated to p50 / p95 / max, the
fallback and blocked counts, and the cheap module import."""

import math
import subprocess
import sys

import numpy as np
import pytest

from planner.records import Plan, PlanStatus, RefinedPath, StageTimes
from testbench.measures import metrics as run_metrics
from testbench.scenario.road import Road, Segment
from testbench.sim.cosim import LOG_COLUMNS, TARGET_LOG_FIELDS, SimResult
from testbench.sim.ego_controller import PlanCycle

SPEED = 25.0
STEP = 5.0


def _plan(s0, offset, ddl_peak, status=PlanStatus.OK):
    """A path at ``offset`` whose l'' is 0 except ``ddl_peak`` at its third station."""
    s = s0 + STEP * np.arange(21)
    ddl = np.zeros_like(s)
    ddl[2] = ddl_peak
    path = RefinedPath(s=s, l=np.full_like(s, offset), dl=np.zeros_like(s), ddl=ddl,
                       dddl=np.zeros_like(s))
    return Plan(planner="test", status=status, message="", grid=None, rough=None, corridor=None,
                path=path, times=StageTimes())


def _result(plans):
    """Cycles every 0.1 s with the ego at s = 25 m/s * t on a straight road at 25 m/s."""
    t = np.round(np.arange(0.0, 0.1 * len(plans), 0.01), 10)
    log = {name: np.zeros_like(t) for name in LOG_COLUMNS}
    log.update(t=t, s=SPEED * t, x=SPEED * t, vx=np.full_like(t, SPEED))
    cycles = [PlanCycle(t=0.1 * k, wall=1e-3, plan=plan) for k, plan in enumerate(plans)]
    return SimResult(status="completed", message="", log=log, target_ids=(),
                     target_sizes=np.zeros((0, 2)),
                     target_log=np.zeros((t.size, 0, len(TARGET_LOG_FIELDS))), snapshots=[],
                     cycles=cycles, collisions=0, min_gap=math.inf, sim_time=float(t[-1]),
                     wall_time=1.0, cpu_time=1.0, monitor_metrics={})


def test_path_metrics_aggregate_over_cycles():
    road = Road((Segment.straight(3000.0),), 2, 3.5)
    peaks = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3]
    offsets = [0.0, 0.1, 0.4, 0.4, 1.4]  # plan-to-plan jumps 0.1, 0.3, 0, 1.0
    statuses = [PlanStatus.OK, PlanStatus.FALLBACK, PlanStatus.OK, PlanStatus.BLOCKED,
                PlanStatus.FALLBACK]
    plans = [_plan(SPEED * 0.1 * k, offsets[k], peaks[k], statuses[k]) for k in range(5)]
    m = run_metrics.path_metrics(_result(plans), road)
    assert set(run_metrics.PATH_METRICS) <= set(m)
    assert m["path_ddl_max_p50"] == pytest.approx(3e-3)
    assert m["path_ddl_max_p95"] == pytest.approx(np.percentile(peaks, 95))
    assert m["path_ddl_max_max"] == pytest.approx(5e-3)
    # one positive spike: no sign change; the ramp up and down is one interval each
    assert m["path_ddl_sign_changes_per_100m_max"] == 0.0
    assert m["path_implied_ay_max"] == pytest.approx(SPEED**2 * 5e-3)
    assert m["path_implied_jerk_max"] == pytest.approx(SPEED**3 * 5e-3 / STEP)
    jumps = [0.1, 0.3, 0.0, 1.0]
    assert m["plan_to_plan_30m_m_p50"] == pytest.approx(np.median(jumps))
    assert m["plan_to_plan_30m_m_p95"] == pytest.approx(np.percentile(jumps, 95))
    assert m["plan_to_plan_30m_m_max"] == pytest.approx(1.0)
    assert m["fallback_cycles"] == 2 and m["blocked_cycles"] == 1


def test_a_single_cycle_has_no_plan_to_plan_value():
    road = Road((Segment.straight(3000.0),), 2, 3.5)
    m = run_metrics.path_metrics(_result([_plan(0.0, 0.0, 1e-3)]), road)
    assert m["path_ddl_max_max"] == pytest.approx(1e-3)
    assert m["plan_to_plan_30m_m_p50"] is None and m["plan_to_plan_30m_m_max"] is None


def test_the_curve_enters_the_implied_acceleration():
    radius = 500.0
    road = Road((Segment.arc(3000.0, 1.0 / radius),), 2, 3.5)
    plans = [_plan(SPEED * 0.1 * k, 0.0, 0.0) for k in range(3)]
    m = run_metrics.path_metrics(_result(plans), road)
    assert m["path_implied_ay_p50"] == pytest.approx(SPEED**2 / radius, rel=1e-12)
    assert m["path_implied_jerk_max"] == pytest.approx(0.0, abs=1e-9)


def test_module_imports_no_scipy():
    # start-up of `testbench run`: metrics and path_quality load SciPy only when used
    code = ("import sys, testbench.measures.metrics, testbench.measures.path_quality, "
            "testbench.measures.criticality; "
            "print(sorted(m for m in sys.modules if m.startswith(('scipy.signal', "
            "'scipy.stats', 'scipy.interpolate'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"
