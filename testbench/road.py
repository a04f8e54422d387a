"""Road geometry: a reference line built from segments, lanes, and the Frenet frame.

The reference line is a chain of segments whose curvature is linear in arc length: a
straight (k = 0), a circular arc (k constant) or a clothoid (k from ``k0`` to ``k1``). It is
the centre line of lane 0 (the rightmost lane); lane ``i`` has its centre at ``l = i * w``
(``l`` positive to the left), matching :meth:`planner.records.LaneLayout.uniform`.

Two evaluations of the reference line are provided and cross-checked in the tests:

* :meth:`Road.reference` (vectorised): closed form per segment, the clothoid through the
  Fresnel integrals (``scipy.special.fresnel``) after completing the square of the heading.
* :meth:`Road.pose_at` (scalar, for the 100 Hz loop): from the nearest exact table node (every
  :data:`TABLE_SPACING` m) one chord step with the mean heading of the step. Exact for
  straights and arcs; for a clothoid of sharpness ``c`` the error is O(c² h⁵), below 1e-9 m
  on the shipped roads.

Beyond either end the reference line continues as a straight tangent.

Frenet -> Cartesian: ``p = r(s) + l n(s)``, heading ``theta_r + atan(l' / (1 - k_r l))``
and curvature from the standard Frenet relations (Werling et al. 2010). Cartesian -> Frenet:
nearest table node (KD-tree), then Newton on ``(p - r(s)) . t(s) = 0``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import fresnel

from planner.records import FloatArray, LaneLayout

TABLE_SPACING = 1.0  # [m] spacing of the exact reference-line table
_LINEAR_SHARPNESS = 1e-12  # [1/m²] below this a segment is treated as an arc
_NEWTON_ITERATIONS = 4


class RoadError(ValueError):
    """A road description is invalid; the message names the field and the expectation."""


@dataclass(frozen=True)
class Segment:
    """One piece of reference line with curvature linear in arc length, k0 -> k1 [1/m]."""

    length: float
    k0: float = 0.0
    k1: float = 0.0

    @staticmethod
    def straight(length: float) -> Segment:
        """A straight of ``length`` metres."""
        return Segment(length, 0.0, 0.0)

    @staticmethod
    def arc(length: float, curvature: float) -> Segment:
        """A circular arc (curvature > 0 turns left)."""
        return Segment(length, curvature, curvature)

    @staticmethod
    def clothoid(length: float, k_start: float, k_end: float) -> Segment:
        """A clothoid (Euler spiral) transition from ``k_start`` to ``k_end``."""
        return Segment(length, k_start, k_end)

    @property
    def sharpness(self) -> float:
        """dk/ds [1/m²]."""
        return (self.k1 - self.k0) / self.length


@dataclass(frozen=True, eq=False)
class ReferencePoints:
    """Reference line sampled at stations ``s``: position, heading, curvature, dk/ds."""

    s: FloatArray
    x: FloatArray
    y: FloatArray
    theta: FloatArray
    kappa: FloatArray
    dkappa: FloatArray


@dataclass(frozen=True, eq=False)
class CartesianPath:
    """A path in the world frame: stations ``s`` (reference arc length), x, y, heading,
    curvature."""

    s: FloatArray
    x: FloatArray
    y: FloatArray
    heading: FloatArray
    curvature: FloatArray


def _segment_points(
    seg: Segment, x0: float, y0: float, th0: float, u: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Exact position and heading at distances ``u`` (0 <= u <= length) into ``seg``."""
    k0, c = seg.k0, seg.sharpness
    theta = th0 + k0 * u + 0.5 * c * u * u
    if abs(c) < _LINEAR_SHARPNESS:
        if abs(k0) < _LINEAR_SHARPNESS:
            return x0 + u * math.cos(th0), y0 + u * math.sin(th0), theta
        return (
            x0 + (np.sin(theta) - math.sin(th0)) / k0,
            y0 - (np.cos(theta) - math.cos(th0)) / k0,
            theta,
        )
    # theta(u) = a + (c/2) (u + k0/c)^2 with a = th0 - k0^2 / (2c); substitute
    # tau = (u + k0/c) sqrt(|c| / pi) so that (c/2)(.)^2 = sign(c) (pi/2) tau^2.
    sign = 1.0 if c > 0 else -1.0
    scale = math.sqrt(abs(c) / math.pi)
    a = th0 - k0 * k0 / (2.0 * c)
    s_end, c_end = fresnel((u + k0 / c) * scale)
    s_start, c_start = fresnel(np.array(k0 / c * scale))
    dc = (c_end - c_start) / scale
    ds = (s_end - s_start) / scale
    x = x0 + math.cos(a) * dc - sign * math.sin(a) * ds
    y = y0 + math.sin(a) * dc + sign * math.cos(a) * ds
    return x, y, theta


class Road:
    """A reference line from :class:`Segment` s with ``n_lanes`` lanes of ``lane_width``."""

    def __init__(
        self,
        segments: tuple[Segment, ...],
        n_lanes: int,
        lane_width: float,
        origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        if not segments:
            raise RoadError("road.segments is empty; expected at least one segment")
        for i, seg in enumerate(segments):
            if not (math.isfinite(seg.length) and seg.length > 0.0):
                raise RoadError(f"road.segments[{i}].length is {seg.length}; expected > 0")
        if n_lanes < 1:
            raise RoadError(f"road.lanes is {n_lanes}; expected >= 1")
        if not lane_width > 0.0:
            raise RoadError(f"road.lane_width is {lane_width}; expected > 0")
        self.segments = tuple(segments)
        self.n_lanes = n_lanes
        self.lane_width = lane_width
        starts = [0.0]
        poses = [origin]
        for seg in self.segments:
            x, y, th = _segment_points(seg, *poses[-1], np.array([seg.length]))
            poses.append((float(x[0]), float(y[0]), float(th[0])))
            starts.append(starts[-1] + seg.length)
        self._starts = starts
        self._poses = poses
        self.length = starts[-1]
        stations: list[FloatArray] = []
        self._seg_offset: list[int] = []
        self._seg_h: list[float] = []
        for start, seg in zip(starts, self.segments, strict=False):
            n = max(1, math.ceil(seg.length / TABLE_SPACING))
            self._seg_offset.append(sum(len(a) for a in stations))
            self._seg_h.append(seg.length / n)
            stations.append(start + np.linspace(0.0, seg.length, n + 1))
        table = self.reference(np.concatenate(stations))
        # nodes on a segment's end are evaluated with that segment's closed form
        for i, (offset, seg) in enumerate(zip(self._seg_offset, self.segments, strict=True)):
            end = offset + len(stations[i]) - 1
            table.x[end], table.y[end], table.theta[end] = self._poses[i + 1]
            table.kappa[end] = seg.k1
        self._table = table
        self._tab_x = table.x.tolist()
        self._tab_y = table.y.tolist()
        self._tab_th = table.theta.tolist()
        self._tree = cKDTree(np.column_stack([table.x, table.y]))

    def lanes(self, ego_lane: int) -> LaneLayout:
        """The lane layout for an ego whose reference lane is ``ego_lane``."""
        return LaneLayout.uniform(self.n_lanes, self.lane_width, ego_lane)

    def lane_center(self, lane: int) -> float:
        """Lateral offset of the centre of ``lane`` (0 = rightmost)."""
        return lane * self.lane_width

    # --- reference line -------------------------------------------------------------------

    def reference(self, s: FloatArray) -> ReferencePoints:
        """Exact reference line at stations ``s`` (vectorised, closed form per segment)."""
        s = np.asarray(s, dtype=float)
        x = np.empty_like(s)
        y = np.empty_like(s)
        th = np.empty_like(s)
        k = np.zeros_like(s)
        dk = np.zeros_like(s)
        n_seg = len(self.segments)
        idx = np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0, n_seg)
        idx = np.where((idx == n_seg) & (s <= self.length), n_seg - 1, idx)
        for i in np.unique(idx):
            mask = idx == i
            if i == n_seg:  # tangent beyond the end
                x_e, y_e, th_e = self._poses[-1]
                u = s[mask] - self.length
                x[mask] = x_e + u * math.cos(th_e)
                y[mask] = y_e + u * math.sin(th_e)
                th[mask] = th_e
                continue
            seg = self.segments[i]
            u = s[mask] - self._starts[i]
            if i == 0:  # tangent before the start (u < 0) continues straight
                before = u < 0.0
                u_in = np.where(before, 0.0, u)
            else:
                before = np.zeros(u.shape, dtype=bool)
                u_in = u
            xs, ys, ths = _segment_points(seg, *self._poses[i], u_in)
            x0, y0, th0 = self._poses[0]
            x[mask] = np.where(before, x0 + u * math.cos(th0), xs)
            y[mask] = np.where(before, y0 + u * math.sin(th0), ys)
            th[mask] = np.where(before, th0, ths)
            k[mask] = np.where(before, 0.0, seg.k0 + seg.sharpness * u_in)
            dk[mask] = np.where(before, 0.0, seg.sharpness)
        return ReferencePoints(s=s, x=x, y=y, theta=th, kappa=k, dkappa=dk)

    def pose_at(self, s: float) -> tuple[float, float, float, float, float]:
        """Scalar reference pose at ``s``: x, y, heading, curvature, dk/ds (fast path)."""
        if s <= 0.0 or s >= self.length:
            end = 0 if s <= 0.0 else -1
            x0, y0, th0 = self._tab_x[end], self._tab_y[end], self._tab_th[end]
            u = s if s <= 0.0 else s - self.length
            return x0 + u * math.cos(th0), y0 + u * math.sin(th0), th0, 0.0, 0.0
        i = min(bisect.bisect_right(self._starts, s) - 1, len(self.segments) - 1)
        seg = self.segments[i]
        c = seg.sharpness
        m = round((s - self._starts[i]) / self._seg_h[i])
        j = self._seg_offset[i] + m
        u = s - self._starts[i] - m * self._seg_h[i]
        k_node = seg.k0 + c * m * self._seg_h[i]
        th0 = self._tab_th[j]
        dth = k_node * u + 0.5 * c * u * u
        # chord of the step: direction = mean heading, length from the mean curvature
        k_mean = dth / u if u != 0.0 else 0.0
        half = 0.5 * k_mean * u
        chord = u * (math.sin(half) / half if abs(half) > 1e-9 else 1.0 - half * half / 6.0)
        direction = th0 + k_node * u / 2.0 + c * u * u / 6.0
        return (
            self._tab_x[j] + chord * math.cos(direction),
            self._tab_y[j] + chord * math.sin(direction),
            th0 + dth,
            k_node + c * u,
            c,
        )

    # --- Frenet <-> Cartesian -------------------------------------------------------------

    def to_cartesian(self, s: FloatArray, l: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Points at Frenet (s, l) in the world frame (vectorised)."""
        ref = self.reference(s)
        l = np.asarray(l, dtype=float)
        return ref.x - l * np.sin(ref.theta), ref.y + l * np.cos(ref.theta)

    def to_frenet(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Frenet (s, l) of world points (vectorised): KD-tree seed, then Newton steps."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        _, j = self._tree.query(np.column_stack([x.ravel(), y.ravel()]))
        s = self._table.s[j].reshape(x.shape)
        for _ in range(_NEWTON_ITERATIONS):
            ref = self.reference(s)
            dx, dy = x - ref.x, y - ref.y
            c, sn = np.cos(ref.theta), np.sin(ref.theta)
            lat = -dx * sn + dy * c
            s = s + (dx * c + dy * sn) / (1.0 - ref.kappa * lat)
        ref = self.reference(s)
        return s, -(x - ref.x) * np.sin(ref.theta) + (y - ref.y) * np.cos(ref.theta)

    def project(self, x: float, y: float, s_hint: float) -> tuple[float, float]:
        """Scalar Frenet (s, l) of (x, y), Newton from ``s_hint`` (within a few metres)."""
        s = s_hint
        lat = 0.0
        for _ in range(_NEWTON_ITERATIONS):
            rx, ry, th, k, _ = self.pose_at(s)
            c, sn = math.cos(th), math.sin(th)
            dx, dy = x - rx, y - ry
            lat = -dx * sn + dy * c
            step = (dx * c + dy * sn) / (1.0 - k * lat)
            s += step
            if abs(step) < 1e-9:
                break
        return s, lat

    def path_to_cartesian(
        self, s: FloatArray, l: FloatArray, dl: FloatArray, ddl: FloatArray
    ) -> CartesianPath:
        """A Frenet path l(s) with l' and l'' as x, y, heading and curvature."""
        ref = self.reference(s)
        l = np.asarray(l, dtype=float)
        dl = np.asarray(dl, dtype=float)
        ddl = np.asarray(ddl, dtype=float)
        one = 1.0 - ref.kappa * l
        dtheta = np.arctan2(dl, one)
        tan_d, cos_d = np.tan(dtheta), np.cos(dtheta)
        curvature = (
            (ddl + (ref.dkappa * l + ref.kappa * dl) * tan_d) * cos_d * cos_d / one + ref.kappa
        ) * cos_d / one
        return CartesianPath(
            s=ref.s,
            x=ref.x - l * np.sin(ref.theta),
            y=ref.y + l * np.cos(ref.theta),
            heading=ref.theta + dtheta,
            curvature=curvature,
        )


def frenet_derivatives(
    l: float, heading_error: float, curvature: float, k_ref: float, dk_ref: float
) -> tuple[float, float]:
    """l' and l'' of a body at offset ``l`` with heading error and path curvature ``curvature``.

    Inverse of the curvature relation in :meth:`Road.path_to_cartesian`:
    ``l' = (1 - k_r l) tan(dtheta)``, ``l'' = -(k_r' l + k_r l') tan(dtheta)
    + (1 - k_r l) / cos²(dtheta) * (k (1 - k_r l) / cos(dtheta) - k_r)``.
    """
    one = 1.0 - k_ref * l
    tan_d = math.tan(heading_error)
    cos_d = math.cos(heading_error)
    dl = one * tan_d
    ddl = -(dk_ref * l + k_ref * dl) * tan_d + one / (cos_d * cos_d) * (
        curvature * one / cos_d - k_ref
    )
    return dl, ddl
