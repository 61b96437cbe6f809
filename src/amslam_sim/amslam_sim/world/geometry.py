"""Axis-aligned boxes, receptacle surfaces, the 0.25 m grid and furniture-local frames.

World frame (see docs/conventions.md): x east, y north, z up, metres. Cell ``(i, j)`` has its
centre at ``(i * 0.25, j * 0.25)`` and covers the square of half-size 0.125 m around it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

GRID_M = 0.25
HALF_CELL_M = GRID_M / 2

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Box:
    """Axis-aligned box ``lo <= p <= hi`` in world metres (x, y, z)."""

    lo: Vec3
    hi: Vec3

    def __post_init__(self) -> None:
        if any(b < a for a, b in zip(self.lo, self.hi, strict=True)):
            raise ValueError(f'box with hi < lo: {self.lo} {self.hi}')

    @staticmethod
    def of(x0: float, y0: float, z0: float, x1: float, y1: float, z1: float) -> Box:
        return Box((float(x0), float(y0), float(z0)), (float(x1), float(y1), float(z1)))

    @property
    def size(self) -> Vec3:
        return tuple(b - a for a, b in zip(self.lo, self.hi, strict=True))  # type: ignore[return-value]

    @property
    def centre(self) -> Vec3:
        return tuple((a + b) / 2 for a, b in zip(self.lo, self.hi, strict=True))  # type: ignore[return-value]

    def translated(self, d: Vec3) -> Box:
        return Box(tuple(a + b for a, b in zip(self.lo, d, strict=True)),  # type: ignore[arg-type]
                   tuple(a + b for a, b in zip(self.hi, d, strict=True)))  # type: ignore[arg-type]

    def contains_point(self, p: Vec3, eps: float = 0.0) -> bool:
        return all(a - eps <= v <= b + eps for a, v, b in zip(self.lo, p, self.hi, strict=True))

    def overlaps_xy(self, x0: float, y0: float, x1: float, y1: float, eps: float = 1e-6) -> bool:
        """True when the footprint overlaps the rectangle by more than ``eps`` on both axes."""
        return (min(self.hi[0], x1) - max(self.lo[0], x0) > eps
                and min(self.hi[1], y1) - max(self.lo[1], y0) > eps)

    def distance_to_point(self, p: Vec3) -> float:
        """Euclidean distance from a point to the box (0 inside)."""
        d = [max(a - v, 0.0, v - b) for a, v, b in zip(self.lo, p, self.hi, strict=True)]
        return math.sqrt(sum(c * c for c in d))


def union(boxes: list[Box]) -> Box:
    """Smallest box containing all boxes."""
    lo = tuple(min(b.lo[k] for b in boxes) for k in range(3))
    hi = tuple(max(b.hi[k] for b in boxes) for k in range(3))
    return Box(lo, hi)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Surface:
    """A horizontal area of a receptacle on which contents stand, world metres.

    ``z`` is the height of the area, ``clearance`` the free height above it (inf when open above).
    """

    x0: float
    y0: float
    x1: float
    y1: float
    z: float
    clearance: float = math.inf

    def translated(self, d: Vec3) -> Surface:
        return Surface(self.x0 + d[0], self.y0 + d[1], self.x1 + d[0], self.y1 + d[1],
                       self.z + d[2], self.clearance)

    @property
    def area(self) -> float:
        return max(0.0, self.x1 - self.x0) * max(0.0, self.y1 - self.y0)


# ---------------------------------------------------------------------------------------------
# Cells


def cell_of(x: float, y: float) -> tuple[int, int]:
    """Grid cell of a world position."""
    return round(x / GRID_M), round(y / GRID_M)


def cell_centre(i: int, j: int) -> tuple[float, float]:
    return i * GRID_M, j * GRID_M


def heading(rotation_deg: int) -> tuple[int, int]:
    """Unit step in cells (di, dj) for a rotation in {0, 90, 180, 270} (clockwise from north)."""
    r = rotation_deg % 360
    return {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}[r]


# ---------------------------------------------------------------------------------------------
# Furniture-local frame: lateral coordinate a (to the right of the front normal), depth d from
# the front face towards the back, height z. A footprint (x0, y0, x1, y1) and the facing (direction
# of the front normal, clockwise from north) fix the mapping.


@dataclass(frozen=True)
class FurnitureFrame:
    """Maps furniture-local boxes (a, d, z) into the world for one footprint and facing."""

    x0: float
    y0: float
    x1: float
    y1: float
    facing_deg: int

    @property
    def width(self) -> float:
        """Lateral extent (along a)."""
        return (self.x1 - self.x0) if self.facing_deg in (0, 180) else (self.y1 - self.y0)

    @property
    def depth(self) -> float:
        """Extent from front to back (along d)."""
        return (self.y1 - self.y0) if self.facing_deg in (0, 180) else (self.x1 - self.x0)

    def point(self, a: float, d: float) -> tuple[float, float]:
        f = self.facing_deg
        if f == 0:
            return self.x0 + a, self.y1 - d
        if f == 180:
            return self.x1 - a, self.y0 + d
        if f == 90:
            return self.x1 - d, self.y1 - a
        if f == 270:
            return self.x0 + d, self.y0 + a
        raise ValueError(f'facing must be 0, 90, 180 or 270, got {f}')

    def box(self, a0: float, a1: float, d0: float, d1: float, z0: float, z1: float) -> Box:
        (xa, ya), (xb, yb) = self.point(a0, d0), self.point(a1, d1)
        return Box.of(min(xa, xb), min(ya, yb), z0, max(xa, xb), max(ya, yb), z1)

    def surface(self, a0: float, a1: float, d0: float, d1: float, z: float,
                clearance: float = math.inf) -> Surface:
        b = self.box(a0, a1, d0, d1, z, z)
        return Surface(b.lo[0], b.lo[1], b.hi[0], b.hi[1], z, clearance)

    def forward(self, d: float) -> Vec3:
        """World displacement of moving ``d`` metres out of the front face."""
        nx, ny = heading(self.facing_deg)
        return nx * d, ny * d, 0.0
