"""Placing furniture, fixtures and clutter into a room (the procedural generator's toolkit).

Every placement keeps the room's free cells connected and keeps a strip in front of each unit
free (deep enough to stand outside its door's sweep), so every receptacle stays reachable.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from amslam_common.objects import kind
from amslam_sim.scenes.layout import WALL_FACING, WALLS, CellRect, FloorPlan
from amslam_sim.world.catalogue import door_sweep_cells
from amslam_sim.world.geometry import GRID_M, FurnitureFrame
from amslam_sim.world.scene import SceneObject
from amslam_sim.world.scene_builder import SceneBuilder

WALL_GAP = 0.005


class LayoutFailedError(RuntimeError):
    """A required piece of furniture did not fit; the generator retries with a new stream."""


@dataclass(frozen=True)
class Placed:
    obj: SceneObject
    rect: CellRect
    facing_deg: int
    wall: str | None = None
    t: int = 0

    @property
    def frame(self) -> FurnitureFrame:
        return FurnitureFrame(*self.rect.footprint, facing_deg=self.facing_deg)


def keep_rows(object_type: str) -> int:
    """Cells to keep free in front of a unit: its door sweep plus one to stand in."""
    return door_sweep_cells(object_type) + 1


class Furnisher:
    """Adds objects to a SceneBuilder while booking their cells in a FloorPlan."""

    def __init__(self, builder: SceneBuilder, plan: FloorPlan, rng: np.random.Generator) -> None:
        self.b, self.plan, self.rng = builder, plan, rng
        self.wall_spans: list[tuple[str, int, int, float]] = []  # (wall, t0, t1, z_top) taken
        self.fixtures: list[tuple[str, int, int, float, float]] = []  # (wall, t0, t1, z0, z1)

    # -- wall units -----------------------------------------------------------------------------
    def wall_slots(self, length: int, depth: int, walls: tuple[str, ...] = WALLS,
                   ) -> list[tuple[str, int]]:
        slots = [(w, t) for w in walls for t in range(self.plan.wall_length(w) - length + 1)]
        order = self.rng.permutation(len(slots))
        return [slots[k] for k in order]

    def wall_unit(self, object_type: str, length: int, depth: int, height: float,
                  rows: int | None = None, walls: tuple[str, ...] = WALLS,
                  required: bool = False, **options: Any) -> Placed | None:
        """A unit with its back to a wall, ``length`` x ``depth`` cells, facing into the room."""
        rows = keep_rows(object_type) if rows is None else rows
        for wall, t in self.wall_slots(length, depth, walls):
            rect = self.plan.wall_rect(wall, t, length, depth)
            facing = WALL_FACING[wall]
            front = FloorPlan.front_rect(rect, facing, rows)
            if self.plan.can_place(rect, [front]):
                self.plan.place(rect, [front], height)
                obj = self.b.add(object_type, rect.footprint, 0.0, height, facing, **options)
                self.wall_spans.append((wall, t, t + length, height))
                return Placed(obj, rect, facing, wall, t)
        if required:
            raise LayoutFailedError(f'no wall slot for {object_type} {length}x{depth}')
        return None

    # -- free-standing units --------------------------------------------------------------------
    def free_unit(self, object_type: str, width: int, depth: int, height: float, ring: int = 1,
                  facing: int | None = None, required: bool = False,
                  **options: Any) -> Placed | None:
        """A unit away from the walls with a ``ring`` of cells around it kept free."""
        facing = int(self.rng.choice([0, 90, 180, 270])) if facing is None else facing
        w, d = (width, depth) if facing in (0, 180) else (depth, width)
        spots = [(i, j) for i in range(ring, self.plan.nx - w - ring + 1)
                 for j in range(ring, self.plan.ny - d - ring + 1)]
        for k in self.rng.permutation(len(spots)):
            i, j = spots[k]
            rect = CellRect(i, j, i + w, j + d)
            ring_rect = rect.grown(ring)
            if self.plan.not_blocked(ring_rect) and self.plan.can_place(rect, []):
                self.plan.place(rect, [ring_rect], height)
                obj = self.b.add(object_type, rect.footprint, 0.0, height, facing, **options)
                return Placed(obj, rect, facing)
        if required:
            raise LayoutFailedError(f'no free spot for {object_type} {width}x{depth}')
        return None

    def beside(self, anchor: Placed, object_type: str, length: int, depth: int, height: float,
               **options: Any) -> Placed | None:
        """A wall unit right next to another one on the same wall (a side table by a bed)."""
        if anchor.wall is None:
            return None
        span = anchor.rect.i1 - anchor.rect.i0 if anchor.wall in 'SN' else \
            anchor.rect.j1 - anchor.rect.j0
        for t in self.rng.permutation([anchor.t - length, anchor.t + span]):
            rect = self.plan.wall_rect(anchor.wall, int(t), length, depth)
            front = FloorPlan.front_rect(rect, anchor.facing_deg, keep_rows(object_type))
            if self.plan.inside(rect) and self.plan.can_place(rect, [front]):
                self.plan.place(rect, [front], height)
                obj = self.b.add(object_type, rect.footprint, 0.0, height, anchor.facing_deg,
                                 **options)
                self.wall_spans.append((anchor.wall, int(t), int(t) + length, height))
                return Placed(obj, rect, anchor.facing_deg, anchor.wall, int(t))
        return None

    def in_front(self, anchor: Placed, object_type: str, width: int, depth: int, height: float,
                 gap: int = 0, facing: int | None = None, **options: Any) -> Placed | None:
        """A unit in front of another, centred on it (a coffee table before a sofa, a chair at a
        desk); ``facing`` defaults to looking back at the anchor."""
        r, f = anchor.rect, anchor.facing_deg
        back = (f + 180) % 360 if facing is None else facing
        along = f in (0, 180)
        span = (r.i1 - r.i0) if along else (r.j1 - r.j0)
        off = (span - width) // 2
        strip = FloorPlan.front_rect(r, f, gap + depth)
        if along:
            j0 = strip.j1 - depth if f == 0 else strip.j0
            rect = CellRect(r.i0 + off, j0, r.i0 + off + width, j0 + depth)
        else:
            i0 = strip.i1 - depth if f == 90 else strip.i0
            rect = CellRect(i0, r.j0 + off, i0 + depth, r.j0 + off + width)
        keep = [FloorPlan.front_rect(rect, f, 1)]
        if self.plan.inside(rect) and self.plan.can_place(rect, keep):
            self.plan.place(rect, keep, height)
            obj = self.b.add(object_type, rect.footprint, 0.0, height, back, **options)
            return Placed(obj, rect, back)
        return None

    def chairs_around(self, table: Placed, n: int) -> list[Placed]:
        """Up to ``n`` chairs (2 x 2 cells) along the long sides of a table, facing it."""
        r, out = table.rect, list[Placed]()
        long_x = (r.i1 - r.i0) >= (r.j1 - r.j0)
        sides = ([(0, r.j0 - 2), (180, r.j1)] if long_x else [(90, r.i0 - 2), (270, r.i1)])
        for facing, pos in sides:
            span = (r.i0, r.i1) if long_x else (r.j0, r.j1)
            for s in range(span[0], span[1] - 1, 2):
                rect = CellRect(s, pos, s + 2, pos + 2) if long_x else CellRect(pos, s, pos + 2,
                                                                               s + 2)
                if len(out) < n and self.plan.not_blocked(rect) \
                        and self.plan.connected_without(rect):
                    self.plan.place(rect, [], 0.9)
                    out.append(Placed(self.b.add('Chair', rect.footprint, 0.0, 0.9, facing),
                                      rect, facing))
        return out

    # -- clutter --------------------------------------------------------------------------------
    def clutter(self, types: list[str], n: int) -> list[SceneObject]:
        """Floor objects in single free cells, keeping the free cells connected."""
        out: list[SceneObject] = []
        cells = self.plan.free_cells()
        for k in self.rng.permutation(len(cells)):
            if len(out) >= n:
                break
            i, j = (int(v) for v in cells[k])
            rect = CellRect(i, j, i + 1, j + 1)
            if not self.plan.can_place(rect, []) or not self._has_free_neighbour(rect):
                continue
            object_type = types[int(self.rng.integers(len(types)))]
            self.plan.place(rect, [], kind(object_type).size[2])
            out.append(self._floor_object(object_type, i, j))
        return out

    def _has_free_neighbour(self, rect: CellRect) -> bool:
        return self.plan.not_blocked(CellRect(rect.i0 - 1, rect.j0, rect.i0, rect.j1)) or \
            self.plan.not_blocked(CellRect(rect.i1, rect.j0, rect.i1 + 1, rect.j1))

    def _floor_object(self, object_type: str, i: int, j: int) -> SceneObject:
        sx, sy, sz = kind(object_type).size
        sx, sy = min(sx, GRID_M - 0.02), min(sy, GRID_M - 0.02)
        x, y = i * GRID_M, j * GRID_M
        return self.b.add(object_type, (x - sx / 2, y - sy / 2, x + sx / 2, y + sy / 2), 0.0, sz)

    # -- wall fixtures --------------------------------------------------------------------------
    def wall_fixture(self, object_type: str, length: int, z0: float, height: float,
                     protrude: float, max_below: float, need_front: bool = False,
                     walls: tuple[str, ...] = WALLS, at: tuple[str, int] | None = None,
                     ) -> SceneObject | None:
        """Something hung on a wall (door, window, painting, towel holder), ``length`` cells wide.

        The furniture below it must be lower than ``max_below``; with ``need_front`` the cells in
        front must be free and are kept free.
        """
        slots = [at] if at is not None else self.wall_slots(length, 1, walls)
        for wall, t in slots:
            rect = self.plan.wall_rect(wall, t, length, 1)
            if not self.plan.inside(rect) or self.plan.height[rect.cells].max() >= max_below \
                    or self._fixture_clash(wall, t, t + length, z0, z0 + height):
                continue
            if need_front and not self.plan.not_blocked(rect):
                continue
            if need_front:
                self.plan.keep(rect)
            self.fixtures.append((wall, t, t + length, z0, z0 + height))
            return self._hang(object_type, wall, rect, z0, height, protrude)
        return None

    def _fixture_clash(self, wall: str, t0: int, t1: int, z0: float, z1: float) -> bool:
        """True when another fixture on the wall is within a cell and overlaps in height."""
        return any(w == wall and t0 < b1 + 1 and a0 < t1 + 1 and z0 < c1 and c0 < z1
                   for w, a0, b1, c0, c1 in self.fixtures)

    def _hang(self, object_type: str, wall: str, rect: CellRect, z0: float, height: float,
              protrude: float) -> SceneObject:
        x0, y0, x1, y1 = rect.footprint
        lo_x, hi_x = -GRID_M / 2, self.plan.nx * GRID_M - GRID_M / 2
        lo_y, hi_y = -GRID_M / 2, self.plan.ny * GRID_M - GRID_M / 2
        fp = {'S': (x0, lo_y + WALL_GAP, x1, lo_y + WALL_GAP + protrude),
              'N': (x0, hi_y - WALL_GAP - protrude, x1, hi_y - WALL_GAP),
              'W': (lo_x + WALL_GAP, y0, lo_x + WALL_GAP + protrude, y1),
              'E': (hi_x - WALL_GAP - protrude, y0, hi_x - WALL_GAP, y1)}[wall]
        return self.b.add(object_type, fp, z0, height, WALL_FACING[wall])
