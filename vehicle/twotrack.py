"""The two-track model of the BMW-5-like car behind the Vehicle protocol.

The equations live in :mod:`vehicle.twotrack_equations` (plain-float Python, the
cross-check of the C model in ``fmus/bmw5``). By default they run compiled by Numba from
that same source (:mod:`vehicle.twotrack_compiled`, imported only when a compiled model is
made, so FMU runs never load Numba); ``compiled=False`` runs them in the interpreter, about
10x slower, with the same results to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from vehicle import twotrack_equations as eq
from vehicle.interface import (
    InitialState,
    VehicleGeometry,
    VehicleInputs,
    VehicleModelError,
    VehicleOutputs,
)
from vehicle.params import BMW5, VehicleParams

SUBSTEP = eq.SUBSTEP
"""Internal fixed integration step [s] (1 kHz)."""

Advance = Callable[[np.ndarray, eq.ModelConstants, float, float, float, float, float, float],
                   None]  # fmt: skip


def _advance_function(compiled: bool) -> Advance:
    if not compiled:
        return eq.advance
    from vehicle.twotrack_compiled import advance

    return advance


class TwoTrackVehicle:
    """The two-track model behind the Vehicle protocol (inputs held over each ``step``)."""

    name = "twotrack"

    def __init__(
        self, params: VehicleParams = BMW5, substep: float = SUBSTEP, compiled: bool = True
    ) -> None:
        params.validate()
        if not substep > 0.0:
            raise ValueError(f"substep is {substep!r}; expected > 0 s")
        self.params = params
        self.geometry: VehicleGeometry = params.geometry()
        self.compiled = compiled
        self._h = substep
        self._constants = eq.model_constants(params)
        self._advance = _advance_function(compiled)
        self.reset(InitialState(0.0, 0.0, 0.0, 0.0))

    # -- protocol ---------------------------------------------------------------------------
    def reset(self, initial: InitialState) -> VehicleOutputs:
        """Start at ``initial`` rolling at vx0 with free-rolling wheels, straight steering."""
        for name in ("x0", "y0", "yaw0", "vx0"):
            value = getattr(initial, name)
            if not math.isfinite(value):
                raise ValueError(f"initial state {name} is {value!r}; expected finite")
        self.t = 0.0
        self._s = eq.initial_state(self._constants, initial.x0, initial.y0, initial.yaw0,
                                   initial.vx0)  # fmt: skip
        return self.outputs()

    def step(self, t_end: float, inputs: VehicleInputs) -> VehicleOutputs:
        """Advance to ``t_end`` [s] with ``inputs`` held, in 1 ms substeps."""
        inputs.validate()
        if not t_end >= self.t - 1e-12:
            raise ValueError(f"t_end {t_end!r} s is before the model time {self.t!r} s")
        self._advance(self._s, self._constants, self._h, self.t, t_end,
                      inputs.steering_wheel_angle, inputs.accel_pedal, inputs.brake_pedal)
        self.t = t_end
        self._check_finite()
        return self.outputs()

    def close(self) -> None:
        """Nothing to release for the Python model."""

    # -- outputs ----------------------------------------------------------------------------
    def outputs(self) -> VehicleOutputs:
        """Current outputs; ax, ay are those of the last substep (0 right after reset)."""
        s = self._s.tolist()
        dfl, dfr = eq.ackermann(self._constants, s[eq.DELTA])
        return VehicleOutputs(
            x=s[eq.X],
            y=s[eq.Y],
            yaw=s[eq.YAW],
            vx=s[eq.VX],
            vy=s[eq.VY],
            yaw_rate=s[eq.YAW_RATE],
            ax=s[eq.AX],
            ay=s[eq.AY],
            road_wheel_angle=0.5 * (dfl + dfr),
        )

    @property
    def wheel_speeds(self) -> tuple[float, float, float, float]:
        """Wheel spin speeds FL, FR, RL, RR [rad/s]."""
        return tuple(self._s[eq.OMEGA : eq.OMEGA + 4].tolist())  # type: ignore[return-value]

    @property
    def wheel_slips(self) -> tuple[float, float, float, float]:
        """Longitudinal slips kappa FL, FR, RL, RR [-] (negative when braking)."""
        dfl, dfr = eq.ackermann(self._constants, float(self._s[eq.DELTA]))
        cos_d = (math.cos(dfl), math.cos(dfr), 1.0, 1.0)
        sin_d = (math.sin(dfl), math.sin(dfr), 0.0, 0.0)
        kappa = eq.wheel_slips(self._s, self._constants, cos_d, sin_d)[2]
        return tuple(kappa.tolist())  # type: ignore[return-value]

    @property
    def brake_limits(self) -> tuple[float, float, float, float]:
        """ABS brake-torque limits FL, FR, RL, RR [N m] (the full-pedal torque when
        released)."""
        return tuple(self._s[eq.BRAKE_LIMIT : eq.BRAKE_LIMIT + 4].tolist())  # type: ignore[return-value]

    @property
    def drive_limit(self) -> float:
        """TCS drive-torque limit [N m] (the maximum wheel torque when released)."""
        return float(self._s[eq.DRIVE_LIMIT])

    def _check_finite(self) -> None:
        values = self._s[: len(eq.STATE_NAMES)].tolist()
        if all(map(math.isfinite, values)):  # every step: the quick answer first
            return
        for name, value in zip(eq.STATE_NAMES, values, strict=True):
            if not math.isfinite(value):
                raise VehicleModelError(
                    f"{self.name}: state {name} became {value!r} at t = {self.t:.3f} s"
                )
