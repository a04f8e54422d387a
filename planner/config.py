"""Configuration of the proposed planner (Algorithm 1), as nested frozen dataclasses.

Every default is the paper's value where the paper gives one (Np = 20, the bounds of eqs. 26
and 28, the weights of eq. 24, C_b and C_p of eqs. 6-7). Each field is a plain scalar so a
caller can override it with :func:`dataclasses.replace`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from planner.records import PlannerInputError


def _require_positive(record: object, names: tuple[str, ...]) -> None:
    """Raise :class:`PlannerInputError` naming the first field of ``names`` that is not > 0."""
    for name in names:
        value = getattr(record, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise PlannerInputError(
                f"{type(record).__name__}.{name} is {value!r}; expected a finite number > 0"
            )


@dataclass(frozen=True)
class EgoGeometry:
    """Ego footprint around its centre of gravity (the Frenet reference point of the ego).

    ``width`` is the BMW 5 Series G30's 1.868 m; ``d_front`` / ``d_rear`` (the paper's d1 /
    d2 in A_sub) are CoG to front / rear bumper: lf 1.268 m plus about 0.85 m front overhang,
    lr 1.620 m plus about 1.2 m rear overhang.
    """

    width: float = 1.868
    d_front: float = 2.1
    d_rear: float = 2.8

    def __post_init__(self) -> None:
        _require_positive(self, ("width", "d_front", "d_rear"))


@dataclass(frozen=True)
class SafetyConfig:
    """Margins added around every target footprint (both in the grid and in the corridor)."""

    lateral_margin: float = 0.3
    longitudinal_margin: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value >= 0.0):
                raise PlannerInputError(f"SafetyConfig.{f.name} is {value!r}; expected >= 0")


@dataclass(frozen=True)
class GridConfig:
    """Frenet grid of eq. (1): fine resolution ``ds`` x ``dl`` when a target is in range.

    ``max_lateral_cells`` limits how many lateral cells the rough path may move between two
    consecutive stations. The grid length is not set here: it is ``2 * Np * MpcConfig.ds``
    (the last receding solve looks Np steps ahead of step Np - 1).
    """

    ds: float = 2.5
    dl: float = 0.5
    max_lateral_cells: int = 1

    def __post_init__(self) -> None:
        _require_positive(self, ("ds", "dl", "max_lateral_cells"))
        if not isinstance(self.max_lateral_cells, int):
            raise PlannerInputError(
                f"GridConfig.max_lateral_cells is {self.max_lateral_cells!r}; expected an int"
            )


@dataclass(frozen=True)
class CostConfig:
    """Transition cost C = C_b + C_p (eqs. 5-7).

    ``block_right_pass``: when the cheapest path still pays the right-of-reference penalty
    (cost >= ``penalty_right``), the situation is reported as ``blocked`` instead of passing
    on the right.
    """

    straight: float = 1.0
    left: float = 1.1
    right: float = 1.5
    penalty_right: float = 1e5
    penalty_left: float = 0.5
    penalty_center: float = 0.1
    center_band: float = 0.1
    block_right_pass: bool = True

    def __post_init__(self) -> None:
        _require_positive(
            self,
            ("straight", "left", "right", "penalty_right", "penalty_left", "penalty_center"),
        )


@dataclass(frozen=True)
class CorridorConfig:
    """Lateral safety corridor (eqs. 11-16).

    Away from obstacles the corridor is the lane the rough path is in, widened to every lane
    the rough path visits within ``lane_change_window`` metres before or after the station, so
    the MPC has room to spread a lane change over that distance.
    """

    lane_change_window: float = 50.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lane_change_window) and self.lane_change_window >= 0.0):
            raise PlannerInputError(
                f"CorridorConfig.lane_change_window is {self.lane_change_window!r}; expected >= 0"
            )


@dataclass(frozen=True)
class MpcConfig:
    """The MPC of eqs. 17-29 and its receding horizon (Algorithm 1, lines 6-10).

    ``ds`` is the MPC step Δs. Fixed 5 m: Np * Δs = 100 m covers one lane change at
    70-110 km/h (3-4 s at 19-31 m/s is 60-120 m, and the receding horizon reaches 2 Np Δs =
    200 m), while one step stays above the ego's d1, d2 so f_i / b_i look one step ahead /
    behind. ``solver`` is ``"daqp"`` or ``"osqp"``.
    """

    horizon: int = 20
    ds: float = 5.0
    u_max: float = 0.05
    delta_dl_max: float = 0.2
    delta_ddl_max: float = 3.5
    w_l: float = 3.0
    w_dl: float = 1500.0
    w_ddl: float = 200.0
    w_end: float = 15.0
    w_u: float = 20.0
    solver: str = "daqp"
    osqp_eps: float = 1e-7

    def __post_init__(self) -> None:
        _require_positive(
            self,
            (
                "horizon",
                "ds",
                "u_max",
                "delta_dl_max",
                "delta_ddl_max",
                "w_l",
                "w_dl",
                "w_ddl",
                "w_end",
                "w_u",
                "osqp_eps",
            ),
        )
        if self.solver not in ("daqp", "osqp"):
            raise PlannerInputError(
                f"MpcConfig.solver is {self.solver!r}; expected 'daqp' or 'osqp'"
            )


@dataclass(frozen=True)
class FallbackConfig:
    """Fallback when the QP fails: reuse the previous plan if it still reaches
    ``min_cover`` metres ahead of the ego, else keep the current lane."""

    min_cover: float = 40.0

    def __post_init__(self) -> None:
        _require_positive(self, ("min_cover",))


@dataclass(frozen=True)
class ProposedConfig:
    """Everything the proposed planner is configured by."""

    ego: EgoGeometry = field(default_factory=EgoGeometry)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    grid: GridConfig = field(default_factory=GridConfig)
    cost: CostConfig = field(default_factory=CostConfig)
    corridor: CorridorConfig = field(default_factory=CorridorConfig)
    mpc: MpcConfig = field(default_factory=MpcConfig)
    fallback: FallbackConfig = field(default_factory=FallbackConfig)

    @property
    def look_ahead(self) -> float:
        """Length [m] the grid and corridor must cover: 2 * Np * Δs."""
        return 2.0 * self.mpc.horizon * self.mpc.ds
