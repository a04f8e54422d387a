"""Oriented rectangular footprints: overlap by the separating axis theorem, and distance.

Two convex polygons are disjoint iff some edge normal of either separates their projections
(separating axis theorem); for rectangles four axes suffice. The distance between disjoint
convex polygons is the smallest distance from a vertex of one to an edge of the other.
"""

from __future__ import annotations

import math
from typing import NamedTuple


class Footprint(NamedTuple):
    """A rectangle: centre (x, y), heading ``yaw`` [rad], ``length`` along it, ``width``.
    (A named tuple: the loop makes one per car per step, and it is made in half the time
    of a frozen dataclass.)"""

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


def _edges(corners: tuple[tuple[float, float], ...]) -> list[tuple[float, float, float, float,
                                                                   float]]:
    """Each edge of a polygon as its start, direction and squared length."""
    out = []
    for k, (ax, ay) in enumerate(corners):
        bx, by = corners[(k + 1) % len(corners)]
        dx, dy = bx - ax, by - ay
        out.append((ax, ay, dx, dy, dx * dx + dy * dy))
    return out


def distance(a: Footprint, b: Footprint) -> float:
    """Smallest distance between the rectangles (0 when they overlap): from every corner of
    each to every edge of the other (the foot of the corner clamped to the edge), with each
    edge's direction and squared length computed once."""
    if overlap(a, b):
        return 0.0
    ca, cb = a.corners(), b.corners()
    hypot = math.hypot
    return min(math.inf, *(
        hypot(px - ax - t * dx, py - ay - t * dy)
        for p, q in ((ca, _edges(cb)), (cb, _edges(ca)))
        for px, py in p
        for ax, ay, dx, dy, d2 in q
        for t in (min(max(((px - ax) * dx + (py - ay) * dy) / d2, 0.0), 1.0),)
    ))


def distance_lower_bound(a: Footprint, b: Footprint) -> float:
    """A cheap lower bound of :func:`distance`: centre distance minus both circumradii."""
    return math.hypot(a.x - b.x, a.y - b.y) - a.radius - b.radius
