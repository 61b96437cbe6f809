"""What ALFRED's data says about one floor plan: reachable cells, fixed objects, where things lie.

Collected over every trajectory of the floor plan (all split files) plus its layout files:

- ``layout``: cells of ``FloorPlanN-layout.npy``; ``visited``: start cells and every cell the
  experts' MoveAhead steps pass through (replayed from ``init_action``).
- ``fixed``: the objects that never move: every receptacle of ``FloorPlanN-openable.json`` and
  every other objectId an expert interacts with that is not one of the trajectory's movable
  objects (faucets, lamps, stove burners, coffee machines...). For each: its anchor (the
  position in its objectId), the poses from which experts interact with it, and the box
  (pixels of the 300 x 300 frame) that its mask covered in the expert's frame (``views``).
- ``sightlines``: (expert pose, world position) of each movable object an expert interacts with
  while it still lies where the trajectory starts it: AI2-THOR showed it from that pose.
- ``contents``: (object type, world position) of objects that an expert picks up from a fixed
  receptacle, labelled with that receptacle (``coordinateReceptacleObjectId`` of the subgoal);
  ``samples``: every movable object's start position in every trajectory (unlabelled).

World coordinates: see :mod:`amslam_sim.alfred.coords` (x east, y north, z up from the floor).
"""

from __future__ import annotations

import json
import statistics
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from amslam_sim.alfred.coords import (
    GridPose,
    cell_of_thor,
    expert_poses,
    floor_height,
    format_id,
    interaction_target,
    object_type,
    start_pose,
    thor_position,
    to_world,
    visited_cells,
)

Vec3 = tuple[float, float, float]
Cell = tuple[int, int]
ID_TOLERANCE_M = 0.006  # AI2-THOR and Python round some positions differently


@dataclass
class FixedEvidence:
    """One fixed object of a floor plan."""

    object_id: str
    object_type: str
    thor: Vec3
    in_openable: bool = False
    openable_pose: GridPose | None = None
    poses: list[tuple[GridPose, str]] = field(default_factory=list)  # (pose, action)
    views: list[tuple[GridPose, tuple[int, int, int, int]]] = field(default_factory=list)
    contents: list[tuple[str, Vec3]] = field(default_factory=list)


@dataclass
class FloorPlanEvidence:
    name: str
    floor: float
    layout: set[Cell]
    visited: set[Cell]
    starts: set[Cell]
    fixed: dict[str, FixedEvidence]
    samples: list[tuple[str, Vec3]]
    n_trajectories: int
    sightlines: list[tuple[GridPose, Vec3]] = field(default_factory=list)

    @property
    def free(self) -> set[Cell]:
        """Cells the agent can stand in: layout, starts and expert-visited cells."""
        return self.layout | self.visited | self.starts

    def anchor(self, object_id: str) -> Vec3:
        """World position of a fixed object's objectId."""
        return to_world(self.fixed[object_id].thor, self.floor)


def is_piece(object_id: str) -> bool:
    """True for the objectId of a slice (or cracked egg) made by SliceObject."""
    return object_type(object_id).endswith(('Sliced', 'Cracked'))


def pickup_parents(traj: dict[str, Any], candidates: dict[str, Vec3]) -> dict[str, str]:
    """objectId -> the receptacle an expert picks it up from, for objects still where the
    trajectory starts them: the subgoal's ``coordinateReceptacleObjectId`` (type and AI2-THOR
    position, times four) matched against ``candidates`` (objectId -> AI2-THOR position)."""
    out: dict[str, str] = {}
    moved: set[str] = set()
    for sub in traj['plan']['high_pddl']:
        pa = sub['planner_action']
        oid = pa.get('objectId', '')
        if pa['action'] == 'PutObject':
            moved.add(oid)
        if pa['action'] != 'PickupObject' or oid in moved:
            continue
        moved.add(oid)
        coord = pa.get('coordinateReceptacleObjectId')
        if not coord:
            continue
        rtype, c = coord[0], coord[1]
        rx, ry, rz = c[0] / 4, c[4] / 4, c[2] / 4
        match = [r for r, (x, y, z) in candidates.items()
                 if (object_type(r).startswith(rtype) or rtype.startswith(object_type(r)))
                 and max(abs(x - rx), abs(y - ry), abs(z - rz)) < 0.011]
        if len(match) == 1:
            out[oid] = match[0]
    return out


def movable_ids(traj: dict[str, Any]) -> dict[str, int]:
    """objectId -> index in ``object_poses`` of every movable object of a trajectory.

    The objectId is the one the expert's actions use when they name the object (AI2-THOR's
    rounding), else the position formatted with two decimals.
    """
    named: dict[str, list[str]] = defaultdict(list)
    for low in traj['plan']['low_actions']:
        api = low['api_action']
        for key in ('objectId', 'receptacleObjectId'):
            oid = api.get(key)
            if oid and len(oid.split('|')) == 4:
                named[oid.split('|')[0]].append(oid)
    out: dict[str, int] = {}
    for k, pose in enumerate(traj['scene']['object_poses']):
        type_name = pose['objectName'].split('_')[0]
        p = pose['position']
        thor = (float(p['x']), float(p['y']), float(p['z']))
        oid = format_id(type_name, thor)
        for candidate in named.get(type_name, ()):
            cx, cy, cz = thor_position(candidate)
            if max(abs(cx - thor[0]), abs(cy - thor[1]), abs(cz - thor[2])) <= ID_TOLERANCE_M:
                oid = candidate
                break
        out.setdefault(oid, k)
    return out


class EvidenceCollector:
    """Accumulates evidence trajectory by trajectory (see :class:`AlfredStore`)."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self._floors: dict[str, list[float]] = defaultdict(list)
        self._visited: dict[str, set[Cell]] = defaultdict(set)
        self._starts: dict[str, set[Cell]] = defaultdict(set)
        self._fixed: dict[str, dict[str, FixedEvidence]] = {}
        self._samples: dict[str, set[tuple[str, Vec3]]] = defaultdict(set)
        self._count: dict[str, int] = defaultdict(int)
        self._sight: dict[str, set[tuple[GridPose, Vec3]]] = defaultdict(set)

    def _fixed_of(self, floor_plan: str) -> dict[str, FixedEvidence]:
        if floor_plan not in self._fixed:
            fixed: dict[str, FixedEvidence] = {}
            path = self.root / 'layouts' / f'{floor_plan}-openable.json'
            if path.is_file():
                for oid, (x, z, rot, hor) in json.loads(path.read_text()).items():
                    i, j = cell_of_thor(x, z)
                    fixed[oid] = FixedEvidence(oid, object_type(oid), thor_position(oid), True,
                                               GridPose(i, j, round(rot) % 360, round(hor)))
            self._fixed[floor_plan] = fixed
        return self._fixed[floor_plan]

    def add(self, traj: dict[str, Any]) -> None:
        fp = traj['scene']['floor_plan']
        floor = floor_height(traj)
        self._count[fp] += 1
        self._floors[fp].append(floor)
        s = start_pose(traj)
        self._starts[fp].add((s.i, s.j))
        self._visited[fp] |= visited_cells(traj)
        fixed = self._fixed_of(fp)
        movable = movable_ids(traj)
        moved: set[str] = set()
        poses = traj['scene']['object_poses']
        for pose, low in expert_poses(traj):
            oid = interaction_target(low)
            if oid in movable and oid not in moved:
                p = poses[movable[oid]]['position']
                world = to_world((float(p['x']), float(p['y']), float(p['z'])), floor)
                x, y, z = (round(v, 3) for v in world)
                self._sight[fp].add((pose, (x, y, z)))
            if low['api_action']['action'] in ('PickupObject', 'PutObject'):
                moved.add(str(low['api_action'].get('objectId', '')))
            if not oid or oid in movable or is_piece(oid):
                continue
            if oid not in fixed:
                fixed[oid] = FixedEvidence(oid, object_type(oid), thor_position(oid))
            fixed[oid].poses.append((pose, low['api_action']['action']))
            args = low.get('discrete_action', {}).get('args')
            bbox = args.get('bbox') if isinstance(args, dict) else None
            if bbox and len(bbox) == 4:
                b0, b1, b2, b3 = (int(v) for v in bbox)
                fixed[oid].views.append((pose, (b0, b1, b2, b3)))
        self._labelled(traj, fixed, movable, floor)
        for pose in traj['scene']['object_poses']:
            p = pose['position']
            world = to_world((float(p['x']), float(p['y']), float(p['z'])), floor)
            x, y, z = (round(v, 2) for v in world)
            self._samples[fp].add((pose['objectName'].split('_')[0], (x, y, z)))

    @staticmethod
    def _labelled(traj: dict[str, Any], fixed: dict[str, FixedEvidence],
                  movable: dict[str, int], floor: float) -> None:
        """Start positions of picked-up objects, labelled with the fixed receptacle they were in."""
        poses = traj['scene']['object_poses']
        ids = {oid: thor_position(oid) for oid in fixed}
        for oid, parent in pickup_parents(traj, ids).items():
            if oid in movable:
                p = poses[movable[oid]]['position']
                world = to_world((float(p['x']), float(p['y']), float(p['z'])), floor)
                fixed[parent].contents.append((object_type(oid), world))

    def finish(self) -> dict[str, FloorPlanEvidence]:
        out = {}
        for fp in self._count:
            path = self.root / 'layouts' / f'{fp}-layout.npy'
            layout: set[Cell] = set()
            if path.is_file():
                layout = {cell_of_thor(float(x), float(z)) for x, z in np.load(path)}
            samples = sorted(self._samples[fp])
            out[fp] = FloorPlanEvidence(fp, statistics.median(self._floors[fp]), layout,
                                        self._visited[fp], self._starts[fp], self._fixed_of(fp),
                                        samples, self._count[fp],
                                        sorted(self._sight[fp], key=repr))
        return out
