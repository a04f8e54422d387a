"""Oriented rectangular footprints: overlap by the separating axis theorem, and distance.

Two convex polygons are disjoint iff some edge normal of either separates their projections
(separating axis theorem); for rectangles four axes suffice. The distance between disjoint
convex polygons is the smallest distance from a vertex of one to an edge of the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Footprint:
    """A rectangle: centre (x, y), heading ``yaw`` [rad], ``length`` along it, ``width``."""

    x: float
    y: float
    yaw: float
    length: float
    width: float

    @property
    def radius(self) -> float:
        """Circumradius (half diagonal)."""
        return 0.5 * math.hypot(self.length, self.width)

    def corners(self) -> tuple[tuple[float, float], ...]:
        """The four corners, counter-clockwise from front-left."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hl, hw = 0.5 * self.length, 0.5 * self.width
        return tuple(
            (self.x + a * hl * c - b * hw * s, self.y + a * hl * s + b * hw * c)
            for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1))
        )


def _separated(a: Footprint, b: Footprint, corners_b: tuple[tuple[float, float], ...]) -> bool:
    """True if one of ``a``'s two axes separates ``a`` from ``b``."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    for (ux, uy), half in (((c, s), 0.5 * a.length), ((-s, c), 0.5 * a.width)):
        centre = a.x * ux + a.y * uy
        proj = [px * ux + py * uy for px, py in corners_b]
        if min(proj) > centre + half or max(proj) < centre - half:
            return True
    return False


def overlap(a: Footprint, b: Footprint) -> bool:
    """Whether the rectangles intersect (touching counts as intersecting)."""
    if math.hypot(a.x - b.x, a.y - b.y) > a.radius + b.radius:
        return False
    return not (_separated(a, b, b.corners()) or _separated(b, a, a.corners()))


def _point_segment(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx, dy = bx - ax, by - ay
    t = min(max(((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0.0), 1.0)
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


def distance(a: Footprint, b: Footprint) -> float:
    """Smallest distance between the rectangles (0 when they overlap)."""
    if overlap(a, b):
        return 0.0
    ca, cb = a.corners(), b.corners()
    best = math.inf
    for p, q in ((ca, cb), (cb, ca)):
        for px, py in p:
            for k in range(4):
                (ax, ay), (bx, by) = q[k], q[(k + 1) % 4]
                best = min(best, _point_segment(px, py, ax, ay, bx, by))
    return best


def distance_lower_bound(a: Footprint, b: Footprint) -> float:
    """A cheap lower bound of :func:`distance`: centre distance minus both circumradii."""
    return math.hypot(a.x - b.x, a.y - b.y) - a.radius - b.radius
