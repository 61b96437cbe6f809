"""The world model: objects with type, boxes, states and parent receptacle, plus the floor grid.

A :class:`Scene` is a closed room (floor, ceiling, four walls: the *shell*) holding
:class:`SceneObject` instances. All geometry is world metres (x east, y north, z up). The floor
grid marks the 0.25 m cells that are floor inside the room; which of them are navigable right now
also depends on the objects that stand on the floor (:mod:`amslam_sim.world.navigation`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np

from amslam_common.objects import ObjectKind, kind
from amslam_sim.world.geometry import Box, Surface, Vec3, union


@dataclass
class SceneObject:
    """One object instance.

    Geometry: ``shape`` is the list of boxes drawn while closed (or always, for objects that do not
    open), ``shape_open`` those drawn while open; ``surfaces`` are where contents stand in the
    current state. ``open_shift`` is how far contents move when the object opens (drawers slide).
    ``facing_deg`` is the direction of the object's front (clockwise from north).
    ``parent`` is the objectId of the receptacle it stands on or in (None: on the floor, fixed to
    a wall, or held: ``is_picked_up``). ``blocks_floor``: the object occupies the navigation grid
    while it stands on the floor. ``controls`` names the object a switch acts on
    (Faucet -> SinkBasin, StoveKnob -> StoveBurner).
    """

    object_id: str
    object_type: str
    shape: list[Box]
    shape_open: list[Box] = field(default_factory=list)
    surfaces: list[Surface] = field(default_factory=list)
    open_shift: Vec3 = (0.0, 0.0, 0.0)
    facing_deg: int = 0
    parent: str | None = None
    controls: str | None = None
    instance_id: int = 0
    is_open: bool = False
    is_toggled: bool = False
    is_heated: bool = False
    is_cooled: bool = False
    is_clean: bool = False
    is_dirty: bool = False
    is_sliced: bool = False
    is_picked_up: bool = False
    blocks_floor: bool = False

    @property
    def kind(self) -> ObjectKind:
        return kind(self.object_type)

    @property
    def boxes(self) -> list[Box]:
        """Boxes of the current state (open shape when open and one exists)."""
        return self.shape_open if (self.is_open and self.shape_open) else self.shape

    @property
    def bbox(self) -> Box:
        """Bounding box of the current state."""
        return union(self.boxes)

    @property
    def closed_bbox(self) -> Box:
        return union(self.shape)

    @property
    def parent_receptacles(self) -> list[str]:
        """ALFRED-style list of the receptacle(s) holding this object (its direct parent)."""
        return [] if self.parent is None else [self.parent]

    def translate(self, d: Vec3) -> None:
        """Move the object's geometry by ``d`` (its contents are moved by :meth:`Scene.move`)."""
        self.shape = [b.translated(d) for b in self.shape]
        self.shape_open = [b.translated(d) for b in self.shape_open]
        self.surfaces = [s.translated(d) for s in self.surfaces]

    def copy(self) -> SceneObject:
        """Independent copy (boxes and surfaces are immutable and shared)."""
        return dataclasses.replace(self, shape=list(self.shape), shape_open=list(self.shape_open),
                                   surfaces=list(self.surfaces))

    def states(self) -> dict[str, object]:
        """ALFRED-named state dictionary (for metadata and goal checks)."""
        return {
            'objectId': self.object_id, 'objectType': self.object_type,
            'isOpen': self.is_open, 'isToggled': self.is_toggled, 'isHeated': self.is_heated,
            'isCooled': self.is_cooled, 'isClean': self.is_clean, 'isDirty': self.is_dirty,
            'isSliced': self.is_sliced, 'isPickedUp': self.is_picked_up,
            'parentReceptacles': self.parent_receptacles,
        }


@dataclass(frozen=True)
class Shell:
    """The room box: interior ``bounds`` and the objectIds of its six inner faces."""

    bounds: Box
    floor: str
    ceiling: str
    wall_west: str
    wall_east: str
    wall_south: str
    wall_north: str


@dataclass(frozen=True)
class SceneRules:
    """Per-scene replacements of the catalogue's interaction tables (None: the catalogue's).

    ``accepts``: receptacle type -> the object types it accepts; ``door_sweep_cells``: openable
    type -> depth of its door's sweep in cells (types not listed: no sweep); ``sliced_into``:
    sliceable type -> (piece type, number of pieces). Replicas of external data (the ALFRED
    replica, :mod:`amslam_sim.alfred.replica`) set them; procedural scenes keep the defaults.
    """

    accepts: Mapping[str, frozenset[str]] | None = None
    door_sweep_cells: Mapping[str, int] | None = None
    sliced_into: Mapping[str, tuple[str, int]] | None = None


@dataclass(frozen=True)
class Pose:
    """An agent pose on the grid: cell (i, j), rotation and camera horizon in degrees."""

    i: int
    j: int
    rotation_deg: int
    horizon_deg: int = 30


@dataclass
class Scene:
    """A room: its shell, objects (by objectId, in creation order) and floor grid.

    ``floor`` is ``bool [ni, nj]``: ``floor[i - origin[0], j - origin[1]]`` is True when cell
    (i, j) is floor inside the room (furniture not taken into account). ``version`` increases with
    every change of object geometry or visibility (renderer and navigation caches key on it).
    """

    name: str
    room_type: str
    shell: Shell
    floor: np.ndarray
    origin: tuple[int, int]
    objects: dict[str, SceneObject]
    agent_start: Pose
    layout_key: tuple = ()
    version: int = 0
    _next_instance: int = 1
    rules: SceneRules = field(default_factory=SceneRules)

    def __post_init__(self) -> None:
        self.floor = np.asarray(self.floor, dtype=bool)
        self.floor.setflags(write=False)
        for obj in self.objects.values():
            if obj.instance_id <= 0:
                obj.instance_id = self.new_instance_id()
            self._next_instance = max(self._next_instance, obj.instance_id + 1)

    # -- identity -----------------------------------------------------------------------------
    def new_instance_id(self) -> int:
        iid = self._next_instance
        self._next_instance += 1
        return iid

    def add(self, obj: SceneObject) -> SceneObject:
        if obj.object_id in self.objects:
            raise ValueError(f'duplicate objectId {obj.object_id}')
        if obj.instance_id <= 0:
            obj.instance_id = self.new_instance_id()
        self._next_instance = max(self._next_instance, obj.instance_id + 1)
        self.objects[obj.object_id] = obj
        self.touch()
        return obj

    def remove(self, object_id: str) -> SceneObject:
        obj = self.objects.pop(object_id)
        self.touch()
        return obj

    def touch(self) -> None:
        """Mark geometry or visibility as changed."""
        self.version += 1

    # -- queries ------------------------------------------------------------------------------
    def get(self, object_id: str) -> SceneObject:
        try:
            return self.objects[object_id]
        except KeyError:
            raise KeyError(f'no object {object_id!r} in scene {self.name}') from None

    def of_type(self, object_type: str) -> list[SceneObject]:
        return [o for o in self.objects.values() if o.object_type == object_type]

    def children(self, object_id: str) -> list[SceneObject]:
        return [o for o in self.objects.values() if o.parent == object_id]

    def descendants(self, object_id: str) -> Iterator[SceneObject]:
        for child in self.children(object_id):
            yield child
            yield from self.descendants(child.object_id)

    def ancestors(self, object_id: str) -> list[SceneObject]:
        out, obj = [], self.get(object_id)
        while obj.parent is not None:
            obj = self.get(obj.parent)
            out.append(obj)
        return out

    def by_instance(self) -> dict[int, SceneObject]:
        return {o.instance_id: o for o in self.objects.values()}

    # -- changes ------------------------------------------------------------------------------
    def move(self, object_id: str, d: Vec3) -> None:
        """Translate an object and everything it holds."""
        self.get(object_id).translate(d)
        for child in self.descendants(object_id):
            child.translate(d)
        self.touch()

    def copy(self) -> Scene:
        """Independent copy of the mutable state (the floor grid is shared, read-only)."""
        objects = {k: o.copy() for k, o in self.objects.items()}
        return dataclasses.replace(self, objects=objects)

    def layout_signature(self) -> tuple:
        """What identifies a layout: room type, room size, and the footprints of large objects
        and of things standing on the floor (small objects on receptacles are not part of it)."""
        lo, hi = self.shell.bounds.lo, self.shell.bounds.hi
        big = sorted(
            (o.object_type, *(round(v, 2) for v in (*o.closed_bbox.lo[:2], *o.closed_bbox.hi[:2])))
            for o in self.objects.values()
            if o.kind.is_large or (o.kind.floor_standing and o.parent is None)
        )
        return (self.room_type, round(hi[0] - lo[0], 2), round(hi[1] - lo[1], 2), tuple(big))
