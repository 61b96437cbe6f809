"""Axis-aligned rectangles on the floor and the 0.25 m grid: clipping, subtraction, tiling.

A rectangle is ``(x0, y0, x1, y1)`` in world metres; cell ``(i, j)`` covers the square of
half-size 0.125 m around ``(0.25 i, 0.25 j)``.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable

from amslam_sim.world.geometry import GRID_M, HALF_CELL_M

Rect = tuple[float, float, float, float]
Cell = tuple[int, int]
EPS_M = 1e-3


def cell_rect(i: int, j: int) -> Rect:
    x, y = i * GRID_M, j * GRID_M
    return x - HALF_CELL_M, y - HALF_CELL_M, x + HALF_CELL_M, y + HALF_CELL_M


def cells_under(r: Rect, eps: float = EPS_M) -> Iterable[Cell]:
    """Cells whose squares overlap the rectangle by more than ``eps`` on both axes."""
    i0 = math.floor((r[0] + eps - HALF_CELL_M) / GRID_M) + 1
    i1 = math.ceil((r[2] - eps + HALF_CELL_M) / GRID_M) - 1
    j0 = math.floor((r[1] + eps - HALF_CELL_M) / GRID_M) + 1
    j1 = math.ceil((r[3] - eps + HALF_CELL_M) / GRID_M) - 1
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            yield i, j


def area(r: Rect) -> float:
    return max(0.0, r[2] - r[0]) * max(0.0, r[3] - r[1])


def contains(r: Rect, x: float, y: float, margin: float = 0.0) -> bool:
    return r[0] - margin <= x <= r[2] + margin and r[1] - margin <= y <= r[3] + margin


def distance(r: Rect, x: float, y: float) -> float:
    """Horizontal distance from a point to the rectangle (0 inside)."""
    dx = max(r[0] - x, 0.0, x - r[2])
    dy = max(r[1] - y, 0.0, y - r[3])
    return math.hypot(dx, dy)


def overlap(a: Rect, b: Rect, eps: float = EPS_M) -> bool:
    return min(a[2], b[2]) - max(a[0], b[0]) > eps and min(a[3], b[3]) - max(a[1], b[1]) > eps


def intersect(a: Rect, b: Rect) -> Rect | None:
    r = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
    return r if r[2] - r[0] > EPS_M and r[3] - r[1] > EPS_M else None


def grow(r: Rect, m: float) -> Rect:
    return r[0] - m, r[1] - m, r[2] + m, r[3] + m


def cover(r: Rect, x: float, y: float, margin: float) -> Rect:
    """The smallest rectangle holding ``r`` and the square of half-size ``margin`` at (x, y)."""
    return (min(r[0], x - margin), min(r[1], y - margin), max(r[2], x + margin),
            max(r[3], y + margin))


def clearance_rect(i: int, j: int, clearance: float) -> Rect:
    """Square of half-size ``clearance`` around the centre of cell (i, j)."""
    x, y = i * GRID_M, j * GRID_M
    return x - clearance, y - clearance, x + clearance, y + clearance


def clip_to_blocked(r: Rect, free: Collection[Cell], keep: tuple[float, float],
                    clearance: float = HALF_CELL_M) -> Rect | None:
    """Shrink ``r`` until no free cell's centre is within ``clearance`` of it (L-infinity; the
    default keeps it off the free cells' squares); each cut keeps the most area, preferring cuts
    that keep the point ``keep`` inside. None when nothing is left."""
    current = r
    for _ in range(64):
        hits = [c for c in cells_under(grow(current, clearance - HALF_CELL_M)) if c in free]
        if not hits:
            return current
        hits.sort(key=lambda c: math.hypot(c[0] * GRID_M - keep[0], c[1] * GRID_M - keep[1]))
        sq = clearance_rect(*hits[0], clearance)
        cuts = [(current[0], current[1], sq[0], current[3]), (sq[2], current[1], current[2],
                current[3]), (current[0], current[1], current[2], sq[1]),
                (current[0], sq[3], current[2], current[3])]
        cuts = [c for c in cuts if c[2] - c[0] > 0.02 and c[3] - c[1] > 0.02]
        if not cuts:
            return None
        current = max(cuts, key=lambda c: (contains(c, *keep), area(c)))
    return None


def subtract(r: Rect, hole: Rect) -> list[Rect]:
    """``r`` minus ``hole`` as up to four rectangles."""
    h = intersect(r, hole)
    if h is None:
        return [r]
    out = [(r[0], r[1], h[0], r[3]), (h[2], r[1], r[2], r[3]),
           (h[0], r[1], h[2], h[1]), (h[0], h[3], h[2], r[3])]
    return [o for o in out if o[2] - o[0] > EPS_M and o[3] - o[1] > EPS_M]


def subtract_all(rects: Iterable[Rect], holes: Iterable[Rect]) -> list[Rect]:
    out = list(rects)
    for hole in holes:
        out = [piece for r in out for piece in subtract(r, hole)]
    return out


def tile_cells(cells: Collection[Cell]) -> list[Rect]:
    """Cover a set of cells with few rectangles (greedy: longest runs along i, then along j)."""
    left = set(cells)
    out: list[Rect] = []
    while left:
        i0, j0 = min(left, key=lambda c: (c[1], c[0]))
        i1 = i0
        while (i1 + 1, j0) in left:
            i1 += 1
        j1 = j0
        while all((i, j1 + 1) in left for i in range(i0, i1 + 1)):
            j1 += 1
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                left.discard((i, j))
        a, b = cell_rect(i0, j0), cell_rect(i1, j1)
        out.append((a[0], a[1], b[2], b[3]))
    return out


def front_edge(r: Rect, facing_deg: int) -> float:
    """Coordinate of the rectangle's front face for a facing (clockwise from north)."""
    return {0: r[3], 90: r[2], 180: r[1], 270: r[0]}[facing_deg % 360]


def oriented(cx: float, cy: float, width: float, depth: float, facing_deg: int) -> Rect:
    """Rectangle of a lateral width and front-to-back depth centred at (cx, cy)."""
    wx, wy = (width, depth) if facing_deg % 180 == 0 else (depth, width)
    return cx - wx / 2, cy - wy / 2, cx + wx / 2, cy + wy / 2
