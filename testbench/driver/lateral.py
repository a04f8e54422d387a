"""Lateral driver models: Stanley and pure pursuit following a path in the world frame.

Both take the vehicle pose and speed and return the steering-wheel angle: the road-wheel
angle they compute times the steering ratio (``ControllerConfig.steering_ratio``), clipped
to ``max_steering_wheel_angle``. The path is a :class:`testbench.driver.tracked_path.TrackedPath`,
a dense polyline with heading and curvature per point (the planner's refined path converted
through the road by :func:`testbench.driver.tracked_path.tracked_path`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from testbench.config.controller import ControllerConfig
from testbench.driver.tracked_path import TrackedPath, wrap_angle


@dataclass(frozen=True)
class DriverGeometry:
    """Axle positions the lateral controllers need [m]."""

    wheelbase: float
    cg_to_front_axle: float


class LateralController(Protocol):
    """A path-following steering law."""

    name: str

    def steer(self, path: TrackedPath, x: float, y: float, yaw: float, speed: float,
              yaw_rate: float) -> float:
        """Steering-wheel angle [rad] for the current pose, speed and yaw rate."""
        ...


def _wheel_angle(config: ControllerConfig, road_wheel: float) -> float:
    limit = config.max_steering_wheel_angle
    return min(max(road_wheel * config.steering_ratio, -limit), limit)


class Stanley:
    """Stanley steering at the front axle with slip feed-forward and yaw damping.

    On an arc the heading error at the front axle already supplies the steering that points
    the front axle along the path (the kinematic angle plus the body's side slip there), so
    the curvature feed-forward is only the front tyres' slip angle, proportional to the
    lateral acceleration ``v² k`` (:class:`testbench.config.controller.StanleyConfig`);
    adding atan(L k) as well would count the kinematic part twice. ``k`` is the path's mean
    curvature over a short preview ahead of the front axle: the replanned path's curvature
    varies from point to point, and the feed-forward (about 10 mrad of road-wheel angle per
    1e-3 1/m at 100 km/h) would turn that into steering jolts.
    """

    name = "stanley"

    def __init__(self, geometry: DriverGeometry, config: ControllerConfig) -> None:
        self.geometry = geometry
        self.config = config
        rear = geometry.wheelbase - geometry.cg_to_front_axle
        self._offset_squared = geometry.wheelbase**2 - rear * rear  # L² - l_r²

    def off_tracking(self, k: float) -> float:
        """Where [m] the front axle runs when the centre of gravity follows a path of
        curvature ``k`` [1/m]: outside it, signed as a lateral error (left of the path
        positive: negative in a left turn, positive in a right turn),
        ``sqrt(R² + L² - l_r²) - R`` with ``R = 1/|k|``, written so that it is exact at
        ``k = 0`` (:class:`testbench.config.controller.StanleyConfig`)."""
        c2 = self._offset_squared
        return -c2 * k / (math.sqrt(1.0 + c2 * k * k) + 1.0)

    def steer(self, path: TrackedPath, x: float, y: float, yaw: float, speed: float,
              yaw_rate: float) -> float:
        """Steering-wheel angle [rad]."""
        g, c = self.geometry, self.config.stanley
        fx = x + g.cg_to_front_axle * math.cos(yaw)
        fy = y + g.cg_to_front_axle * math.sin(yaw)
        error, heading, _, _, _, k = path.preview(fx, fy, length=max(c.preview_time * speed,
                                                                      1.0))
        if c.cg_on_path:
            error -= self.off_tracking(k)
        delta = (
            wrap_angle(heading - yaw)
            - math.atan2(c.gain * error, speed + c.softening)
            + c.slip_feedforward * speed * speed * k
            - c.yaw_damping * (yaw_rate - speed * k)
        )
        return _wheel_angle(self.config, delta)


class PurePursuit:
    """Pure pursuit from the rear axle with a speed-dependent look-ahead distance and a slip
    feed-forward from the path's mean curvature up to the look-ahead point
    (:class:`testbench.config.controller.PurePursuitConfig`)."""

    name = "pure-pursuit"

    def __init__(self, geometry: DriverGeometry, config: ControllerConfig) -> None:
        self.geometry = geometry
        self.config = config

    def steer(self, path: TrackedPath, x: float, y: float, yaw: float, speed: float,
              yaw_rate: float) -> float:
        """Steering-wheel angle [rad]; ``yaw_rate`` is not used by pure pursuit."""
        del yaw_rate
        g, c = self.geometry, self.config.pure_pursuit
        rear = g.wheelbase - g.cg_to_front_axle
        rx, ry = x - rear * math.cos(yaw), y - rear * math.sin(yaw)
        lookahead = max(c.min_lookahead, c.lookahead_time * speed)
        _, _, _, tx, ty, k = path.preview(rx, ry, lookahead, lookahead)
        alpha = wrap_angle(math.atan2(ty - ry, tx - rx) - yaw)
        distance = math.hypot(tx - rx, ty - ry)
        slip = c.understeer + 2.0 * g.wheelbase * c.rear_slip / max(distance, 1.0)
        delta = math.atan2(2.0 * g.wheelbase * math.sin(alpha), distance) + slip * speed**2 * k
        return _wheel_angle(self.config, delta)


CONTROLLERS: dict[str, type[Stanley] | type[PurePursuit]] = {
    "stanley": Stanley,
    "pure-pursuit": PurePursuit,
}


def make_controller(kind: str, geometry: DriverGeometry,
                    config: ControllerConfig) -> LateralController:
    """The lateral controller named ``kind`` (``stanley`` or ``pure-pursuit``)."""
    try:
        cls = CONTROLLERS[kind]
    except KeyError:
        raise ValueError(
            f"controller {kind!r} is unknown; expected one of {', '.join(CONTROLLERS)}"
        ) from None
    return cls(geometry, config)
