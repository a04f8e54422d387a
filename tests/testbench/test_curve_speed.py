"""Curve speed and the CoG-on-path Stanley: hand-computed limits and a tight turn driven."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from run_helpers import run_into

from testbench import scenario as scenarios
from testbench.config.controller import ControllerConfig, CurveConfig
from testbench.config.overrides import apply_overrides
from testbench.driver.lateral import DriverGeometry, Stanley
from testbench.driver.speed_control import SpeedController
from testbench.driver.tracked_path import TrackedPath
from testbench.scenario.road import CartesianPath

CONFIG = ControllerConfig()
RADIUS = 6.0  # [m] a city right turn


def _straight_then_arc(straight: float) -> TrackedPath:
    """``straight`` metres along x, then a left arc of RADIUS, points every 0.5 m (the arc's
    first point, at the tangent, already of its curvature); stations = distance along."""
    a = np.arange(0.0, straight + 20.0, 0.5)
    theta = np.maximum(a - straight, 0.0) / RADIUS
    x = np.where(a <= straight, a, straight + RADIUS * np.sin(theta))
    y = np.where(a <= straight, 0.0, RADIUS * (1.0 - np.cos(theta)))
    k = np.where(a < straight, 0.0, 1.0 / RADIUS)
    return TrackedPath(CartesianPath(a, x, y, theta, k), compiled=False)


def test_curve_speed_brakes_to_reach_each_points_limit_there():
    # window 0.5 m: each point's curvature is its segment's. 8 m/s, the arc 10 m ahead: its
    # limit sqrt(3 x 6) = 4.24 m/s takes (18 - 64) / (2 x 10) = -2.3 m/s²; the segment
    # before it (mean 1/12 1/m, limit² 36) asks (36 - 64) / 19 = -1.47 only
    ctl = SpeedController(CONFIG.speed, CONFIG.gap, 13.9, curve=CurveConfig(window=0.5))
    assert ctl.curve_acceleration(8.0, _straight_then_arc(10.0), 0.0) == pytest.approx(-2.3)
    # inside the arc: its limit at once, over the 1 m floor of the distance
    ctl = SpeedController(CONFIG.speed, CONFIG.gap, 13.9, curve=CurveConfig(window=0.5))
    assert ctl.curve_acceleration(8.0, _straight_then_arc(10.0), 12.0) == pytest.approx(-23.0)
    # 20 m ahead is beyond the look-ahead 8² / (2 x 2) + 0.5 = 16.5 m: no bound yet
    assert ctl.curve_acceleration(8.0, _straight_then_arc(20.0), 0.0) == math.inf


def test_curve_speed_leaves_highway_curves_and_a_switched_off_driver_alone():
    # the paper's R = 500 m arc at 120 km/h: its limit sqrt(1500) = 38.7 m/s is above the set
    # speed, so no point of it is slow
    a = np.arange(0.0, 400.0, 0.5)
    theta = a / 500.0
    arc = TrackedPath(CartesianPath(a, 500.0 * np.sin(theta), 500.0 * (1.0 - np.cos(theta)),
                                    theta, np.full_like(a, 1.0 / 500.0)), compiled=False)
    ctl = SpeedController(CONFIG.speed, CONFIG.gap, 120.0 / 3.6)
    assert ctl.curve_acceleration(120.0 / 3.6, arc, 0.0) == math.inf
    off = apply_overrides(CONFIG, {"curve": {"enabled": False}})
    ctl = SpeedController(off.speed, off.gap, 13.9, curve=off.curve)
    assert ctl.curve_acceleration(8.0, _straight_then_arc(10.0), 0.0) == math.inf


def test_stanley_puts_the_front_axle_outside_so_the_centre_of_gravity_stays_on_the_path():
    # BMW 5: L = 2.888 m, l_r = 1.62 m; on R = 6 m the front axle runs sqrt(36 + 2.888² -
    # 1.62²) - 6 = 0.4588 m outside the CoG's circle, on R = 500 m 5.7 mm
    stanley = Stanley(DriverGeometry(2.888, 1.268), CONFIG)
    assert stanley.off_tracking(1.0 / 6.0) == pytest.approx(
        -(math.sqrt(36.0 + 2.888**2 - 1.62**2) - 6.0), abs=1e-12)
    assert stanley.off_tracking(-1.0 / 6.0) == pytest.approx(0.4588, abs=1e-4)
    assert stanley.off_tracking(1.0 / 500.0) == pytest.approx(-0.0057, abs=1e-4)
    assert stanley.off_tracking(0.0) == 0.0


TIGHT_TURN = """
name = "tight_turn"
duration = 9.0
[road]
lanes = 1
lane_width = 3.5
segments = [
  { type = "straight", length = 50.0 },
  { type = "clothoid", length = 4.0, curvature_start = 0.0, curvature_end = -0.0833 },
  { type = "arc", length = 14.85, curvature = -0.0833 },
  { type = "clothoid", length = 4.0, curvature_start = -0.0833, curvature_end = 0.0 },
  { type = "straight", length = 100.0 },
]
[ego]
lane = 0
s0 = 20.0
speed_kmh = 40.0
"""


def _tight_turn(tmp_path: Path, controller: dict[str, object]) -> dict[str, float]:
    """A 90° right turn of 12 m radius entered at 40 km/h, on the Python vehicle."""
    tmp_path.mkdir()
    path = tmp_path / "tight_turn.toml"
    path.write_text(TIGHT_TURN + "[controller]\n" + "".join(
        f"[controller.{table}]\n{key} = {str(value).lower()}\n"
        for table, (key, value) in controller.items()))
    outcome = run_into(tmp_path / "run", scenarios.load(str(path)), vehicle_kind="twotrack")
    return {"status": outcome.status, **outcome.metrics}


@pytest.mark.slow
def test_a_tight_turn_that_threw_the_driver_off_the_road_is_driven_through(tmp_path):
    # the driver that keeps 40 km/h through the turn would need 10.3 m/s²: it slides wide
    # and leaves the road on the outside
    before = _tight_turn(tmp_path / "before", {"curve": ("enabled", False),
                                               "stanley": ("cg_on_path", False)})
    assert before["status"] == "off_road"
    assert before["lat_acc_min"] < -8.0
    # slowing to sqrt(3 x 12) = 6 m/s it drives through, within the lane
    after = _tight_turn(tmp_path / "after", {})
    assert after["status"] == "completed"
    # (the monitor places the corners as on a straight road, which on R = 12 m puts the rear
    # ones some 2.8² / 24 = 0.33 m too far in: the footprint stayed within the lane)
    assert after["road_edge_excess_max_m"] < 0.1
    assert before["road_edge_excess_max_m"] > 0.5
    assert after["vx_min_mps"] < 6.2
    assert after["lat_acc_min"] > -3.5
