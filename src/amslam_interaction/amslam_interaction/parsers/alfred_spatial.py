"""Where a small object stands when the plan does not say: a spatial rule over the floor plan.

The paper decides the container of each small object from AI2-THOR's spatial relationships. In
ALFRED's plans, a ``PickupObject`` names the receptacle the object is in
(``coordinateReceptacleObjectId``), except for about 5% of pickups: objects AI2-THOR lists in no
receptacle (on a bathtub's rim, on a TV stand's lower shelf, beside a sink, on the floor). For
those, the receptacle the object stands on is derived from positions:

- the object's position is the one in its objectId ``Type|x|y|z`` (AI2-THOR metres, y up; in this
  data a movable object's objectId is its position at the start of the trajectory);
- the receptacles of the floor plan are the keys of ``layouts/FloorPlanN-openable.json``, each an
  objectId ``Type|x|y|z`` (``Sink|x|y|z|SinkBasin`` is a SinkBasin);
- an object less than :data:`ON_FLOOR_M` above the floor stands on the floor: no container (the
  floor is not an ALFRED receptacle);
- otherwise, among the receptacles that are not closed ones (:data:`CLOSED_RECEPTACLES`: an object
  AI2-THOR lists in no receptacle is not shut inside a cabinet) and whose position is at most
  :data:`ABOVE_M` above the object's, the one nearest in the horizontal plane, if it is within
  :data:`REACH_M`; else no container.

The limits are round numbers checked on alfred_train alone. Of its 8,745 pickups with a recorded
receptacle, the 4,681 from an open receptacle other than a counter top (whose receptacle the
openable file lists) lie within 1.0 m of the receptacle's position in 99.3% of cases, and that
position is at most 0.5 m above the object's in all but one. Counter tops are large (only 74% of
their objects lie within 1.0 m of the position in their objectId): an object far from a counter's
centre gets the nearer sink basin, or nothing. ``docs/parsers.md`` gives how often the rule's
answer is the receptacle the instructions name.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from amslam_sim.alfred import data as alfred_data
from amslam_sim.alfred.coords import floor_height, object_type, thor_position

ON_FLOOR_M = 0.10
ABOVE_M = 0.5
REACH_M = 1.0
CLOSED_RECEPTACLES: frozenset[str] = frozenset({'Cabinet', 'Drawer', 'Fridge', 'Microwave', 'Safe'})

Vec3 = tuple[float, float, float]
Locator = Callable[[str], str | None]


@dataclass(frozen=True, order=True)
class Receptacle:
    """A receptacle instance of a floor plan: its type and AI2-THOR position (metres, y up)."""

    object_type: str
    position: Vec3


def receptacles_from_ids(object_ids: list[str]) -> tuple[Receptacle, ...]:
    """Receptacles of objectIds ``Type|x|y|z[|Part]``, sorted (independent of their order)."""
    return tuple(sorted(Receptacle(object_type(oid), thor_position(oid)) for oid in object_ids))


@lru_cache(maxsize=256)
def floor_plan_receptacles(floor_plan: str, directory: str | None = None
                           ) -> tuple[Receptacle, ...]:
    """The receptacles of ``layouts/<floor_plan>-openable.json``; empty when the file is missing."""
    try:
        path = alfred_data.data_dir(directory) / 'layouts' / f'{floor_plan}-openable.json'
    except alfred_data.AlfredDataError:
        return ()
    if not Path(path).is_file():
        return ()
    return receptacles_from_ids(list(json.loads(path.read_text())))


@lru_cache(maxsize=256)
def floor_plan_object_types(floor_plan: str, directory: str | None = None) -> frozenset[str]:
    """ORACLE: every object type of ``layouts/<floor_plan>-objects.json`` (empty when missing)."""
    try:
        path = alfred_data.data_dir(directory) / 'layouts' / f'{floor_plan}-objects.json'
    except alfred_data.AlfredDataError:
        return frozenset()
    if not Path(path).is_file():
        return frozenset()
    return frozenset(str(t) for t in json.loads(path.read_text()))


def standing_on(position: Vec3, floor_y: float, receptacles: tuple[Receptacle, ...]) -> str | None:
    """Type of the receptacle an object at ``position`` stands on (module rule), None for none."""
    x, y, z = position
    if y - floor_y < ON_FLOOR_M:
        return None
    best: tuple[float, str] | None = None
    for rec in receptacles:
        if rec.object_type in CLOSED_RECEPTACLES or rec.position[1] > y + ABOVE_M:
            continue
        d = math.hypot(rec.position[0] - x, rec.position[2] - z)
        if d <= REACH_M and (best is None or (d, rec.object_type) < best):
            best = (d, rec.object_type)
    return best[1] if best else None


def locator(traj: Mapping[str, Any], directory: str | None = None) -> Locator:
    """objectId -> the type of what it stands on at the start of the trajectory (or None)."""
    scene = traj.get('scene') or {}
    if 'floor_plan' not in scene or 'init_action' not in scene:
        return lambda object_id: None
    receptacles = floor_plan_receptacles(scene['floor_plan'], directory)
    floor_y = floor_height(traj)

    def where(object_id: str) -> str | None:
        try:
            position = thor_position(object_id)
        except (IndexError, ValueError):
            return None
        return standing_on(position, floor_y, receptacles)

    return where
