"""Build a :class:`Scene` from object types, footprints and parents.

Both the procedural generator and scene replicas built from data use this. Positions are world
metres (x east, y north, z up); a footprint is ``(x0, y0, x1, y1)``.

    b = SceneBuilder('demo', 'kitchen', Box.of(-0.125, -0.125, 0, 3.875, 3.875, 2.6))
    table = b.add('DiningTable', (1.0, 1.0, 2.0, 1.75), height=0.75)
    b.add('Apple', (1.2, 1.2, 1.28, 1.28), z0=0.751, parent=table.object_id)
    scene = b.build(Pose(2, 2, 0, 30))
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from amslam_common.objects import kind
from amslam_sim.world.geometry import GRID_M, HALF_CELL_M, Box, FurnitureFrame
from amslam_sim.world.scene import Pose, Scene, SceneObject, Shell
from amslam_sim.world.shapes import build

Footprint = tuple[float, float, float, float]
WALL_T = 0.1


def object_id(object_type: str, box: Box) -> str:
    """ALFRED-style ``Type|x|y|z`` from the centre of the object's box."""
    cx, cy, cz = box.centre
    return f'{object_type}|{cx:+.2f}|{cy:+.2f}|{cz:+.2f}'


def floor_grid(bounds: Box) -> tuple[np.ndarray, tuple[int, int]]:
    """Cells whose whole square lies inside the room bounds: (bool [ni, nj], origin cell)."""
    i0 = math.ceil((bounds.lo[0] + HALF_CELL_M) / GRID_M - 1e-6)
    i1 = math.floor((bounds.hi[0] - HALF_CELL_M) / GRID_M + 1e-6)
    j0 = math.ceil((bounds.lo[1] + HALF_CELL_M) / GRID_M - 1e-6)
    j1 = math.floor((bounds.hi[1] - HALF_CELL_M) / GRID_M + 1e-6)
    return np.ones((i1 - i0 + 1, j1 - j0 + 1), dtype=bool), (i0, j0)


def unique_id(base: str, taken: Mapping[str, object]) -> str:
    """``base``, or ``base|2``, ``base|3``... whichever is not taken."""
    oid, n = base, 1
    while oid in taken:
        n += 1
        oid = f'{base}|{n}'
    return oid


def make_object(object_type: str, footprint: Footprint, z0: float = 0.0,
                height: float | None = None, facing_deg: int = 0, parent: str | None = None,
                controls: str | None = None, blocks_floor: bool | None = None,
                states: dict[str, bool] | None = None, taken: Mapping[str, object] | None = None,
                **options: object) -> SceneObject:
    """A new object of a type over a footprint (see :meth:`SceneBuilder.add`); its objectId
    avoids the ids in ``taken``."""
    k = kind(object_type)
    h = k.size[2] if height is None else height
    built = build(object_type, FurnitureFrame(*footprint, facing_deg=facing_deg), z0, h, **options)
    block = k.floor_standing and parent is None if blocks_floor is None else blocks_floor
    box = Box.of(footprint[0], footprint[1], z0, footprint[2], footprint[3], z0 + h)
    obj = SceneObject(
        object_id=unique_id(object_id(object_type, box), taken or {}),
        object_type=object_type, shape=built.shape, shape_open=built.shape_open,
        surfaces=built.surfaces, open_shift=built.open_shift, facing_deg=facing_deg,
        parent=parent, controls=controls, blocks_floor=block)
    for name, value in (states or {}).items():
        if not hasattr(obj, name):
            raise AttributeError(f'{object_type}: no state {name!r}')
        setattr(obj, name, value)
    return obj


class SceneBuilder:
    """Collects objects; ``build`` adds the shell and returns the scene."""

    def __init__(self, name: str, room_type: str, bounds: Box, floor: np.ndarray | None = None,
                 origin: tuple[int, int] | None = None, layout_key: tuple = ()) -> None:
        self.name, self.room_type, self.bounds = name, room_type, bounds
        self.layout_key = layout_key
        grid, grid_origin = floor_grid(bounds)
        self.floor = grid if floor is None else np.asarray(floor, dtype=bool)
        self.origin = grid_origin if origin is None else origin
        self.objects: dict[str, SceneObject] = {}
        self.shell = self._add_shell()

    # -- objects ------------------------------------------------------------------------------
    def add(self, object_type: str, footprint: Footprint, z0: float = 0.0,
            height: float | None = None, facing_deg: int = 0, parent: str | None = None,
            controls: str | None = None, blocks_floor: bool | None = None,
            states: dict[str, bool] | None = None, **options: object) -> SceneObject:
        """Add an object standing on ``z0`` over a footprint; returns it.

        ``height`` defaults to the catalogue's. ``states`` sets fields such as ``is_dirty``.
        ``options`` go to the type's shape builder (e.g. ``base=`` for a CounterTop).
        """
        obj = make_object(object_type, footprint, z0, height, facing_deg, parent, controls,
                          blocks_floor, states, taken=self.objects, **options)
        self.objects[obj.object_id] = obj
        return obj

    # -- shell --------------------------------------------------------------------------------
    def _unique_id(self, base: str) -> str:
        return unique_id(base, self.objects)

    def _add_shell(self) -> Shell:
        lo, hi = self.bounds.lo, self.bounds.hi
        t = WALL_T
        slabs = {
            'wall_west': ('Wall', Box.of(lo[0] - t, lo[1], lo[2], lo[0], hi[1], hi[2])),
            'wall_east': ('Wall', Box.of(hi[0], lo[1], lo[2], hi[0] + t, hi[1], hi[2])),
            'wall_south': ('Wall', Box.of(lo[0], lo[1] - t, lo[2], hi[0], lo[1], hi[2])),
            'wall_north': ('Wall', Box.of(lo[0], hi[1], lo[2], hi[0], hi[1] + t, hi[2])),
            'floor': ('Floor', Box.of(lo[0], lo[1], lo[2] - t, hi[0], hi[1], lo[2])),
            'ceiling': ('Ceiling', Box.of(lo[0], lo[1], hi[2], hi[0], hi[1], hi[2] + t)),
        }
        ids = {}
        for field_name, (object_type, box) in slabs.items():
            oid = self._unique_id(object_id(object_type, box))
            self.objects[oid] = SceneObject(oid, object_type, shape=[box])
            ids[field_name] = oid
        return Shell(bounds=self.bounds, **ids)

    def build(self, agent_start: Pose) -> Scene:
        return Scene(name=self.name, room_type=self.room_type, shell=self.shell, floor=self.floor,
                     origin=self.origin, objects=dict(self.objects), agent_start=agent_start,
                     layout_key=self.layout_key)
