"""The path the lateral driver follows: the planner's refined path as a dense world polyline.

:func:`tracked_path` turns a :class:`planner.records.RefinedPath` into a
:class:`TrackedPath` once per planning cycle: l(s) and l'(s) are resampled at a fixed
spacing with the cubic Hermite interpolant of (s, l, l') (the same polynomial as
``scipy.interpolate.CubicHermiteSpline``, evaluated here in closed form because building a
spline object per cycle cost more than the resampling itself), l'' linearly, the path is
continued :data:`PATH_EXTENSION` metres at its end offset and converted to x, y, heading and
curvature through the road.

:class:`TrackedPath` is then queried every controller step: :meth:`TrackedPath.locate` (the
foot of a point, from a moving hint), :meth:`TrackedPath.point_at` and
:meth:`TrackedPath.mean_curvature`, or all three in one :meth:`TrackedPath.preview`, which
the drivers call: compiled (``testbench/driver/tracked.c``, the same bits as the Python
methods) where the kernels are built, since in Python the three cost some 6 µs a step
(about 5 % of the closed loop).
"""

from __future__ import annotations

import bisect
import ctypes
import functools
import itertools
import math
import operator
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from planner.compiled import KernelLibrary, address, row_addresses
from planner.records import FloatArray, RefinedPath
from testbench.scenario.road import CartesianPath, Road

PATH_EXTENSION = 60.0  # [m] the refined path is continued at its end offset this far
CHUNK = 96  # points a tracked path converts at a time (48 m at the default 0.5 m spacing)


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped to (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


_I64, _PTR, _DBL = ctypes.c_int64, ctypes.c_void_p, ctypes.c_double
KERNELS = KernelLibrary(
    "driver", Path(__file__).parent, ("resample.c", "tracked.c"),
    (("resample_path", (_I64, _PTR, _PTR, _PTR, _PTR, _I64, _I64, _DBL, _PTR, _PTR, _PTR, _PTR),
      ctypes.c_int),
     ("tracked_query", (_PTR, _DBL, _DBL, _DBL, _DBL, _PTR), ctypes.c_int)),
)
"""resample.c (:func:`resampled_frenet`) and tracked.c (:meth:`TrackedPath.preview`), the
compiled forms of the driver's per-cycle and per-step path work (:mod:`planner.compiled`)."""


class PathPoint(NamedTuple):
    """The foot of a point on a :class:`TrackedPath`: index of the polyline segment, signed
    lateral error (positive when the point is left of the path), heading and distance along
    the path (curvature is read over a preview with :meth:`TrackedPath.mean_curvature`).
    (A named tuple: two are made every step.)"""

    index: int
    error: float
    heading: float
    along: float


class _PathState(ctypes.Structure):
    """``tracked_path`` of tracked.c: the held points' arrays, how many are held, the
    hint and the curvature held past the end."""

    _fields_ = (("x", ctypes.c_void_p), ("y", ctypes.c_void_p), ("heading", ctypes.c_void_p),
                ("along", ctypes.c_void_p), ("seg_curvature", ctypes.c_void_p),
                ("seg_length", ctypes.c_void_p), ("seg_turn", ctypes.c_void_p),
                ("held", ctypes.c_int64), ("count", ctypes.c_int64), ("hint", ctypes.c_int64),
                ("last_curvature", ctypes.c_double))


# tracked.c's answers: done, or a point not held yet is needed (else: a segment of length 0)
_DONE, _MORE = 0, 1


class TrackedPath:
    """A polyline with heading and curvature, projected onto with a moving hint.

    Between two points the curvature counts as the mean of its two end values (trapezoid
    rule); beyond the last point the path continues with the last point's curvature.

    The points are held in Python lists (a query in Python reads a few of them, which costs
    less from a list than from an array) and in arrays for the compiled :meth:`preview`
    (``compiled=False``: it calls the Python methods). :meth:`converted` fills them in
    chunks as the queries reach further (:meth:`_extend`): the driver reads the first tens
    of metres of a path that is replaced after one planning cycle, so most of it is never
    converted. Its ``convert(index)`` gives the points at the indices ``index`` and must
    give each point the same value whatever the indices it is asked with; every query
    answers as if the whole path were held (the last point is converted with the first
    chunk).
    """

    def __init__(self, path: CartesianPath, compiled: bool = True) -> None:
        """The whole of ``path``, held at once."""
        arrays = tuple(np.asarray(a, dtype=float)
                       for a in (path.s, path.x, path.y, path.heading, path.curvature))
        self._start(len(path.x), lambda index: CartesianPath(*(a[index] for a in arrays)),
                    len(path.x), compiled, None)

    @classmethod
    def converted(cls, count: int, convert: Callable[[np.ndarray], CartesianPath],
                  chunk: int, compiled: bool = True,
                  lane_curvature: Callable[[np.ndarray], np.ndarray] | None = None
                  ) -> TrackedPath:
        """A path of ``count`` points given by ``convert(index)`` (the points at the indices
        of an integer array), converted ``chunk`` points at a time as queries reach them.
        ``lane_curvature(index)``: the curvature of the road's line at the points' lateral
        offsets, which :meth:`slow_points` reads instead of the path's own (None: the
        path's)."""
        path = cls.__new__(cls)
        path._start(count, convert, chunk, compiled, lane_curvature)
        return path

    def _start(self, count: int, convert: Callable[[np.ndarray], CartesianPath],
               chunk: int, compiled: bool,
               lane_curvature: Callable[[np.ndarray], np.ndarray] | None) -> None:
        if count < 2:
            raise ValueError(f"TrackedPath needs at least 2 points, got {count}")
        self._count = count
        self._chunk = max(chunk, 2)
        self._convert = convert
        self._lane_curvature = lane_curvature
        # the arrays the kernel reads: x, y, heading, along per point; curvature, length and
        # turn per segment
        self._points = np.empty((4, count))
        self._segments = np.empty((3, count - 1))
        self._state = _PathState(*row_addresses(self._points), *row_addresses(self._segments),
                                 0, count, 0, math.nan)
        lib = KERNELS.load() if compiled else None
        self._query = lib.tracked_query if lib is not None else None
        self._state_address = ctypes.addressof(self._state)
        self._out = np.empty(6)
        self._out_address = address(self._out)
        self.stations: list[float] = []  # the road stations the points were made at
        self.x: list[float] = []
        self.y: list[float] = []
        self.heading: list[float] = []
        self.curvature: list[float] = []
        self.along: list[float] = []
        self._seg_curvature: list[float] = []
        self._seg_length: list[float] = []
        self._seg_turn: list[float] = []
        self._slow: tuple[np.ndarray, np.ndarray] | None = None  # slow_points, once asked
        self._extend()

    @property
    def complete(self) -> bool:
        """Whether every point is converted."""
        return len(self.x) == self._count

    def _extend(self) -> bool:
        """Convert the next chunk of points (False when there is none left)."""
        m, n = len(self.x), self._count
        if m == n:
            return False
        start, stop = max(m - 1, 0), min(m + self._chunk, n)  # one point shared for the hops
        first = m == 0 and stop < n
        index = np.arange(start, stop + 1 if first else stop)
        if first:  # the last point too: its curvature continues the path beyond its end
            index[-1] = n - 1
        part = self._convert(index)
        x, y = np.asarray(part.x, dtype=float), np.asarray(part.y, dtype=float)
        curvature = np.asarray(part.curvature, dtype=float)
        stations = np.asarray(part.s, dtype=float)
        state = self._state
        if first:
            state.last_curvature = float(curvature[-1])
            x, y, curvature, stations = x[:-1], y[:-1], curvature[:-1], stations[:-1]
            heading = np.asarray(part.heading, dtype=float)[:-1]
        else:
            heading = np.asarray(part.heading, dtype=float)
        fresh = slice(m - start, None)  # the points not held yet
        self.stations += stations[fresh].tolist()
        self.x += x[fresh].tolist()
        self.y += y[fresh].tolist()
        self.heading += heading[fresh].tolist()
        self.curvature += curvature[fresh].tolist()
        # math.hypot and a running sum, as a point-by-point loop would compute them
        hops = map(math.hypot, (x[1:] - x[:-1]).tolist(), (y[1:] - y[:-1]).tolist())
        if m == 0:
            self.along += itertools.accumulate(hops, initial=0.0)
        else:
            self.along += itertools.accumulate(hops, initial=self.along[-1])
            self.along.pop(m)  # the shared point, already held
        along = np.array(self.along[start:])
        seg_length = along[1:] - along[:-1]
        seg_curvature = 0.5 * (curvature[:-1] + curvature[1:])
        seg_turn = seg_curvature * seg_length
        self._seg_curvature += seg_curvature.tolist()
        self._seg_length += seg_length.tolist()
        self._seg_turn += seg_turn.tolist()
        held = len(self.x)
        self._points[:, m:held] = (x[fresh], y[fresh], heading[fresh], along[m - start:])
        self._segments[:, start:held - 1] = (seg_curvature, seg_length, seg_turn)
        state.held = held
        if stop == n:
            state.last_curvature = self.curvature[-1]
        return True

    def convert_all(self) -> TrackedPath:
        """Convert every point not held yet; returns the path."""
        while self._extend():
            pass
        return self

    def _reach(self, along: float) -> None:
        """Convert chunks until the held points reach distance ``along`` (or the end)."""
        while self.along[-1] < along and self._extend():
            pass

    def along_at(self, station: float) -> float:
        """Distance along the path [m] of its point at road station ``station`` (linear
        between points; the ends extrapolated along the first or last segment)."""
        self._reach_station(station)
        s, a = self.stations, self.along
        i = min(max(bisect.bisect_right(s, station) - 1, 0), len(s) - 2)
        return a[i] + (station - s[i]) * (a[i + 1] - a[i]) / (s[i + 1] - s[i])

    def _reach_station(self, station: float) -> None:
        """Convert chunks until the held points reach road station ``station`` (or the end)."""
        while self.stations[-1] < station and self._extend():
            pass

    def slow_points(self, lateral_acceleration: float, window: float, reach: float,
                    cap: float) -> tuple[np.ndarray, np.ndarray]:
        """The points within ``reach`` metres of the path's start whose speed limit
        ``sqrt(lateral_acceleration / |k|)`` lies below ``cap`` [m/s], ``k`` the mean over
        the ``window`` metres from the point (trapezoid rule) of the road's curvature at the
        path's offset (``lane_curvature`` of :meth:`converted`; the path's own curvature
        where there is none): their distances along the path and their limits squared
        [m²/s²]. Computed on the first call: a path lives one planning cycle, and the driver
        asks with the same values every step. Where no point's own curvature reaches
        ``lateral_acceleration / cap²`` (no window's mean can then), the answer is known
        before any point is converted: the highway case."""
        if self._slow is None:
            lane = (None if self._lane_curvature is None
                    else self._lane_curvature(np.arange(self._count)))
            if lane is not None and not (np.abs(lane) * (cap * cap)
                                         > lateral_acceleration).any():
                self._slow = np.empty(0), np.empty(0)
                return self._slow
            self._reach(reach + window)
            along = np.array(self.along)
            k = np.array(self.curvature) if lane is None else lane[:len(along)]
            turn = np.concatenate(([0.0], np.cumsum(0.5 * (k[1:] + k[:-1])
                                                    * (along[1:] - along[:-1]))))
            inside = int(np.searchsorted(along, reach, side="right"))
            ends = np.minimum(np.searchsorted(along, along[:inside] + window), len(along) - 1)
            length = along[ends] - along[:inside]
            mean = np.abs(turn[ends] - turn[:inside]) / np.where(length > 0.0, length, 1.0)
            limit2 = lateral_acceleration / np.maximum(mean, 1e-12)
            slow = limit2 < cap * cap
            self._slow = along[:inside][slow], limit2[slow]
        return self._slow

    def locate(self, px: float, py: float) -> PathPoint:
        """Foot of (px, py), searching from the previous foot: forward while the foot lies
        beyond the segment's end, then backward while it lies before the segment's start."""
        x, y = self.x, self.y  # the lists themselves: _extend adds to them in place
        i = self._state.hint
        forward = True
        while True:  # one loop for both walks: each segment's parameter computed inline
            x0, y0 = x[i], y[i]
            dx, dy = x[i + 1] - x0, y[i + 1] - y0
            t = ((px - x0) * dx + (py - y0) * dy) / (dx * dx + dy * dy)
            if forward and t > 1.0 and (i < len(x) - 2 or self._extend()):
                i += 1
            elif t < 0.0 and i > 0:
                forward = False
                i -= 1
            else:
                break
        self._state.hint = i
        # beyond either end the path continues as its end tangent
        fx = x0 + t * dx
        fy = y0 + t * dy
        tc = 0.0 if t < 0.0 else t  # min(max(t, 0.0), 1.0) as max and min decide
        tc = 1.0 if tc > 1.0 else tc
        h0 = self.heading[i]
        heading = h0 + tc * wrap_angle(self.heading[i + 1] - h0)
        seg_heading = math.atan2(dy, dx)
        error = -(px - fx) * math.sin(seg_heading) + (py - fy) * math.cos(seg_heading)
        a0 = self.along[i]
        return PathPoint(i, error, heading, a0 + t * (self.along[i + 1] - a0))

    def mean_curvature(self, start: int, along: float, length: float) -> float:
        """Mean curvature over ``[along, along + length]``, counted from segment ``start`` on
        (the end curvature held past the end).

        The segments' shares are added one by one in path order, so the result is the same
        to the last bit as a plain loop over every segment (closed-loop runs amplify
        last-bit differences into visibly different metrics); the segments wholly inside
        the window are summed by ``functools.reduce`` over precomputed shares.
        """
        end = along + length
        self._reach(end)
        a = self.along
        last = len(a) - 2  # the last segment held (the path's last when the window passes it)
        first = bisect.bisect_right(a, along, start + 1) - 1  # first segment ending past along
        final = min(bisect.bisect_left(a, end) - 1, last)  # last segment starting before end
        total = covered = 0.0
        last_curvature = self._state.last_curvature
        if first > last or final < first:  # the window lies beyond the path's end
            return (total + last_curvature * length) / length
        lo, hi = max(a[first], along), min(a[first + 1], end)
        if hi > lo:
            total += self._seg_curvature[first] * (hi - lo)
            covered += hi - lo
        if final > first:
            total = functools.reduce(operator.add, self._seg_turn[first + 1:final], total)
            covered = functools.reduce(operator.add, self._seg_length[first + 1:final], covered)
            # a plain loop stops once the window is covered (rounding can do that just
            # before the last segment's sliver)
            hi = min(a[final + 1], end)
            if covered < length and hi > a[final]:
                total += self._seg_curvature[final] * (hi - a[final])
                covered += hi - a[final]
        return (total + last_curvature * (length - covered)) / length

    def point_at(self, along: float) -> tuple[float, float]:
        """Point at distance ``along`` from the start (end tangent extrapolated)."""
        self._reach(along)
        a, i = self.along, self._state.hint
        # the segment a walk from the last foot reaches: forward while the next segment
        # starts before ``along``, else back to the last segment starting at or before it
        if a[i] <= along:
            i = min(bisect.bisect_left(a, along, i + 1) - 1, len(a) - 2)
        else:
            i = max(bisect.bisect_right(a, along, 0, i) - 1, 0)
        t = (along - a[i]) / (a[i + 1] - a[i])
        return (self.x[i] + t * (self.x[i + 1] - self.x[i]),
                self.y[i] + t * (self.y[i + 1] - self.y[i]))

    def preview(self, px: float, py: float, ahead: float = math.nan, length: float = math.nan
                ) -> tuple[float, float, float, float, float, float]:
        """What a driver reads of the path in one step: the foot of (px, py)
        (:meth:`locate`: its error, heading and distance along the path), then the point
        ``ahead`` metres past the foot (:meth:`point_at`; x, y) and the mean curvature over
        ``length`` metres from it (:meth:`mean_curvature`); each NaN when its distance is
        NaN. One call of the compiled kernel (tracked.c), or these methods with
        ``compiled=False`` or without the kernels: the same bits."""
        if self._query is None:
            foot = self.locate(px, py)
            tx, ty = (math.nan, math.nan) if math.isnan(ahead) else self.point_at(
                foot.along + ahead)
            k = math.nan if math.isnan(length) else self.mean_curvature(foot.index, foot.along,
                                                                        length)
            return foot.error, foot.heading, foot.along, tx, ty, k
        while True:
            status = self._query(self._state_address, px, py, ahead, length,
                                 self._out_address)
            if status == _DONE:
                error, heading, along, tx, ty, k = self._out.tolist()
                return error, heading, along, tx, ty, k
            if status != _MORE:
                raise ZeroDivisionError("float division by zero (a segment of length 0)")
            self._extend()


def hermite_resample(s: FloatArray, l: FloatArray, dl: FloatArray, at: FloatArray
                     ) -> tuple[FloatArray, FloatArray]:
    """l and l' at stations ``at`` of the piecewise cubic through (s, l) with slopes ``dl``.

    The coefficients and the power-series evaluation are those of
    ``scipy.interpolate.CubicHermiteSpline(s, l, dl)`` (outside ``s`` the end cubics
    continue), so the result is the same to the last bit; ``s`` must increase strictly.
    """
    h = s[1:] - s[:-1]  # np.diff, without its Python-level dispatch
    if not (h > 0.0).all():
        raise ValueError("refined path stations s must increase strictly")
    slope = (l[1:] - l[:-1]) / h
    d0 = dl[:-1]
    t = (d0 + dl[1:] - 2 * slope) / h
    c0, c1 = t / h, (slope - d0) / h - t
    # np.clip, without its dispatch
    i = np.minimum(np.maximum(np.searchsorted(s, at, side="right") - 1, 0), len(s) - 2)
    u = at - s[i]
    u2 = u * u
    # the spline's c3 and c2 are l and l' at the interval's start; each picked once
    c0, c1, c2 = c0[i], c1[i], d0[i]
    value = l[i] + c2 * u + c1 * u2 + c0 * (u2 * u)
    slope_at = c2 + c1 * u * 2.0 + c0 * u2 * 3.0
    return value, slope_at


def resampled_frenet_numpy(path: RefinedPath, n: int, n_ext: int, resolution: float
                           ) -> FloatArray:
    """The (4, n + n_ext) stations, l, l' and l'' the driver follows (:func:`tracked_path`):
    ``path`` sampled at ``numpy.linspace(s[0], s[-1], n)`` (l and l' by
    :func:`hermite_resample`, l'' linearly), then ``n_ext`` stations every ``resolution``
    metres beyond its end at its last l, with l' = l'' = 0."""
    s0, s1 = float(path.s[0]), float(path.s[-1])
    s = np.linspace(s0, s1, n)
    if len(path.s) >= 2:
        l, dl = hermite_resample(path.s, path.l, path.dl, s)
        ddl = np.interp(s, path.s, path.ddl)
    else:
        l, dl, ddl = np.full(n, path.l[0]), np.zeros(n), np.zeros(n)
    ext = s1 + np.arange(1, n_ext + 1) * resolution
    return np.array([np.concatenate([s, ext]), np.concatenate([l, np.full(n_ext, l[-1])]),
                     np.concatenate([dl, np.zeros(n_ext)]),
                     np.concatenate([ddl, np.zeros(n_ext)])])


def resampled_frenet(path: RefinedPath, n: int, n_ext: int, resolution: float) -> FloatArray:
    """:func:`resampled_frenet_numpy`, compiled where the kernels are built
    (:mod:`planner.compiled`; the same bits): some 25 NumPy calls every planning cycle in
    one."""
    lib = KERNELS.load()
    m = len(path.s)
    if lib is None or m < 2:
        return resampled_frenet_numpy(path, n, n_ext, resolution)
    s, l, dl, ddl = (np.ascontiguousarray(a, dtype=float)
                     for a in (path.s, path.l, path.dl, path.ddl))
    out = np.empty((4, n + n_ext))
    if lib.resample_path(m, address(s), address(l), address(dl), address(ddl), n, n_ext,
                         resolution, *row_addresses(out)) != 0:
        raise ValueError("refined path stations s must increase strictly")
    return out


def tracked_path(road: Road, path: RefinedPath, resolution: float) -> TrackedPath:
    """The refined ``path`` resampled every ``resolution`` metres, extended by
    :data:`PATH_EXTENSION` at its end offset, in the world frame; its curve speed
    (:meth:`TrackedPath.slow_points`) reads the road's curvature at the path's offset, not
    the path's own, so the planner's lane changes and swerves do not slow the driver."""
    s0, s1 = float(path.s[0]), float(path.s[-1])
    n = max(2, math.ceil((s1 - s0) / resolution) + 1)
    n_ext = math.ceil(PATH_EXTENSION / resolution)
    frenet = resampled_frenet(path, n, n_ext, resolution)
    s, l, dl, ddl = frenet

    def lane_curvature(index: np.ndarray) -> np.ndarray:
        """The curvature of the line at the path's offset l from the reference line."""
        k = road.curvature(s[index])
        return k / (1.0 - k * l[index])

    return TrackedPath.converted(
        n + n_ext, lambda index: road.path_to_cartesian(s[index], l[index], dl[index],
                                                        ddl[index]), CHUNK,
        lane_curvature=lane_curvature)
