"""Run metrics (DESIGN.md "A run folder") from the logged time series.

* Lateral jerk ``jerk_y = d(ay)/dt``: ``ay`` (body frame, at the CoG) is low-pass filtered
  with a zero-phase 2nd-order Butterworth filter (``JERK_CUTOFF_HZ``, forward-backward so no
  lag) and then differentiated with central differences (``numpy.gradient``). Without the
  filter the derivative of a 100 Hz signal is dominated by integration noise.
* Curvature of the driven path: ``yaw_rate / vx`` (0 below 1 m/s), i.e. the yaw-rate
  curvature; it ignores the side-slip rate, which is small at these speeds.
* ``steering_angle_*``: the steering-wheel angle commanded to the vehicle [rad].
* ``tracking_error_*``: |lateral distance| between the CoG and the planned path the driver is
  following, evaluated each controller step *before* a replan replaces that path (at t = 0,
  where there is no earlier plan, it is 0). It is not zero by construction: the proposed
  planner starts a new plan from the previous plan's state (stitching), not from the ego.

Wall-clock measurements are listed in :data:`TIMING_METRICS`: everything else is a function
of the scenario and seed only, identical run to run.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, filtfilt

from planner.records import FloatArray
from testbench.cosim import SimResult

JERK_CUTOFF_HZ = 5.0
MIN_CURVATURE_SPEED = 1.0  # [m/s]
TIMING_METRICS: tuple[str, ...] = (
    "plan_time_mean_s", "plan_time_median_s", "plan_time_p95_s", "plan_time_total_s",
    "wall_time_s", "real_time_factor",
)


def lateral_jerk(t: FloatArray, ay: FloatArray) -> FloatArray:
    """d(ay)/dt after zero-phase low-pass filtering (see module docstring)."""
    if len(t) < 3:
        return np.zeros_like(ay)
    fs = 1.0 / float(np.median(np.diff(t)))
    b, a = butter(2, min(JERK_CUTOFF_HZ / (0.5 * fs), 0.99))
    filtered = filtfilt(b, a, ay, padlen=min(3 * max(len(a), len(b)), len(ay) - 1))
    return np.gradient(filtered, t)


def path_curvature(vx: FloatArray, yaw_rate: FloatArray) -> FloatArray:
    """Curvature of the driven path, ``yaw_rate / vx``."""
    safe = np.where(vx > MIN_CURVATURE_SPEED, vx, 1.0)
    return np.where(vx > MIN_CURVATURE_SPEED, yaw_rate / safe, 0.0)


def _extremes(name: str, values: FloatArray) -> dict[str, float]:
    if values.size == 0:
        return {f"{name}_max": 0.0, f"{name}_min": 0.0}
    return {f"{name}_max": float(np.max(values)), f"{name}_min": float(np.min(values))}


def compute(result: SimResult) -> dict[str, float | int]:
    """All metrics of ``result`` (the REQUIRED_METRICS of the run folder and extras)."""
    log = result.log
    derived = derived_columns(result)
    jerk, curvature = derived["jerk_y"], derived["curvature"]
    walls = np.array([c.wall for c in result.cycles], dtype=float)
    tracking = np.abs(log["tracking_error"])
    metrics: dict[str, float | int] = {
        **_extremes("lat_acc", log["ay"]),
        **_extremes("jerk", jerk),
        **_extremes("curvature", curvature),
        **_extremes("steering_angle", log["steering_wheel_angle"]),
        "plan_time_mean_s": float(walls.mean()) if walls.size else 0.0,
        "plan_time_median_s": float(np.median(walls)) if walls.size else 0.0,
        "plan_time_p95_s": float(np.percentile(walls, 95)) if walls.size else 0.0,
        "plan_time_total_s": float(walls.sum()),
        "plan_cycles": len(result.cycles),
        "min_gap_m": float(result.min_gap) if np.isfinite(result.min_gap) else -1.0,
        "collisions": result.collisions,
        "sim_time_s": result.sim_time,
        "wall_time_s": result.wall_time,
        "real_time_factor": result.sim_time / result.wall_time if result.wall_time > 0 else 0.0,
        "tracking_error_median_m": float(np.median(tracking)) if tracking.size else 0.0,
        "tracking_error_max_m": float(np.max(tracking)) if tracking.size else 0.0,
        "gap_keeping_fraction": float(np.mean(log["gap_mode"])) if tracking.size else 0.0,
        **detection_metrics(result),
    }
    return metrics


def detection_metrics(result: SimResult) -> dict[str, float | int]:
    """Road departure and loss of control (:mod:`testbench.monitors`): 0/1 flags from the
    run's status, the monitors' extreme values, and the time spent in minimal-risk braking."""
    log = result.log
    peaks = {k: v for k, v in result.monitor_metrics.items() if np.isfinite(v)}
    return {
        "off_road": int(result.status == "off_road"),
        "loss_of_control": int(result.status == "loss_of_control"),
        **peaks,
        "minimal_risk_time_s": float(np.sum(log["minimal_risk"]) * np.median(np.diff(log["t"])))
        if log["t"].size > 1 else 0.0,
    }


def derived_columns(result: SimResult) -> dict[str, FloatArray]:
    """The time-series columns computed after the run: ``jerk_y`` and ``curvature``."""
    log = result.log
    return {
        "jerk_y": lateral_jerk(log["t"], log["ay"]),
        "curvature": path_curvature(log["vx"], log["yaw_rate"]),
    }
