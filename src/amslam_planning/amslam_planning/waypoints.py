"""Affordance-aware waypoints: target class (and container) -> map pose ``(row, col, rot)``.

Large objects (the 20 map channels), from the semantic map, in the paper's 3 steps:

1. ``(p_r, p_c)``: the most confident cell of the class.
2. ``(r', c')``: the navigable cell nearest to it in Euclidean distance, among the cells the agent
   can reach (when its pose is known) and excluding the object's cells. Ties go to the cell
   from which the object is closest to straight ahead, then the shorter path from the agent,
   then row-major order. (Euclidean rather than BFS distance: the object cell is an obstacle, so
   a grid distance *to* it is not defined; BFS is used only for reachability and ties.)
   When several cells share the maximum confidence (typical of 0/1 oracle maps: one cell per
   footprint cell of a counter), the pair (object cell, navigable cell) is chosen jointly by the
   same key, so the agent approaches the nearest, squarest-on part of the object.
3. ``r*``: the rotation whose heading makes the smallest angle with the direction to the object
   (ties: fewer turns from the agent's rotation, then 0, 90, 180, 270). Then back up ``delta``
   cells opposite to ``r*`` (Fridge 3; Safe, Cabinet, Drawer 2; else 1). If the backed-up cell,
   or any cell between it and ``(r', c')``, is not navigable (or not reachable), fewer steps are
   used, down to 0.

Small objects, from the observation store: the map pose of the sighting with the largest
confident mask (its horizon is kept as a hint; the planner searches the horizon on arrival). A
small object never seen falls back to its container's waypoint.

Ablation switches (paper Table 4): ``use_object_map=False`` (large classes only via instance
mask sightings), ``use_instance_masks=False`` (small classes only via their container / the
map), ``use_backup=False`` (no back-up steps).
"""

from __future__ import annotations

import math
import re
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from amslam_common.map_frame import ROTATIONS, MapPose, forward_vector, normalize_rotation
from amslam_common.vocabulary import STRUCTURE_TYPES, is_large, map_type
from amslam_mapping.neural_slam import SemanticMap
from amslam_mapping.small_objects import SmallObjectStore

from .dijkstra import cost_to_go
from .errors import MappingError, NoPathError, NotObservedError, UnknownClassError

BACKUP_STEPS: Mapping[str, int] = MappingProxyType(
    {'Fridge': 3, 'Safe': 2, 'Cabinet': 2, 'Drawer': 2})
"""Back-up steps per class (appendix "The Backing up Steps"); every other class backs up 1.
Safe is listed for fidelity, but with the paper's vocabulary it is a small type, whose
waypoints come from sightings and are not backed up."""
DEFAULT_BACKUP_STEPS = 1

_TYPE_NAME = re.compile(r'^[A-Z][A-Za-z]*$')


@dataclass(frozen=True)
class WaypointConfig:
    """Rules and ablation switches of :class:`WaypointGenerator`.

    Attributes:
        use_object_map: large classes from the semantic map (False: only from sightings).
        use_instance_masks: classes from mask sightings (False: small ones only via container).
        use_backup: apply the back-up steps.
        large_fallback_to_masks: a large class absent from the map (or unreachable there) may use
            its best sighting instead (not in the paper, which does not say what happens then).
        backup_steps: per-class back-up steps (default :data:`BACKUP_STEPS`, others 1).
        min_map_confidence: a large class is "on the map" when its best cell reaches this.
        known_types: the accepted class names; None accepts any CamelCase name that is not a
            structure type (Floor, Wall, ...).
    """

    use_object_map: bool = True
    use_instance_masks: bool = True
    use_backup: bool = True
    large_fallback_to_masks: bool = True
    backup_steps: Mapping[str, int] = field(default_factory=lambda: dict(BACKUP_STEPS))
    default_backup_steps: int = DEFAULT_BACKUP_STEPS
    min_map_confidence: float = 0.5
    known_types: frozenset[str] | None = None


@dataclass(frozen=True)
class Waypoint:
    """A navigation goal and why it was chosen.

    Attributes:
        target: the class asked for.
        resolved_type: the class the pose was derived from (``target`` or its container).
        source: ``'object_map'`` or ``'instance_mask'``.
        row, col, rot: the goal map pose.
        reason: human-readable explanation.
        object_cell: most confident map cell of the class (object-map waypoints).
        approach_cell: nearest navigable cell before backing up (object-map waypoints).
        backup_requested, backup_used: back-up steps by rule and actually applied.
        horizon_hint: horizon of the sighting (instance-mask waypoints), deg.
        mask_area, confidence: the sighting's mask area (px) and score (instance-mask waypoints).
        notes: the failed attempts before this one (e.g. target never seen -> container).
    """

    target: str
    resolved_type: str
    source: str
    row: int
    col: int
    rot: int
    reason: str
    object_cell: tuple[int, int] | None = None
    approach_cell: tuple[int, int] | None = None
    backup_requested: int = 0
    backup_used: int = 0
    horizon_hint: int | None = None
    mask_area: int | None = None
    confidence: float | None = None
    notes: tuple[str, ...] = ()

    @property
    def pose(self) -> MapPose:
        """The goal as a :class:`MapPose`."""
        return MapPose(self.row, self.col, self.rot)

    @property
    def via_container(self) -> bool:
        """True when the container's waypoint stands in for the target's."""
        return self.resolved_type != self.target


def view_angle_deg(cell: tuple[int, int], target: tuple[int, int], rot: int) -> float:
    """Angle (deg) between heading ``rot`` at ``cell`` and the direction to ``target``."""
    dr, dc = target[0] - cell[0], target[1] - cell[1]
    norm = math.hypot(dr, dc)
    if norm == 0:
        return 0.0
    fr, fc = forward_vector(rot)
    cosine = max(-1.0, min(1.0, (dr * fr + dc * fc) / norm))
    return math.degrees(math.acos(cosine))


def turns_between(rot_a: int, rot_b: int) -> int:
    """Fewest 90-degree rotations from ``rot_a`` to ``rot_b`` (0, 1 or 2)."""
    k = (normalize_rotation(rot_b) - normalize_rotation(rot_a)) % 360 // 90
    return min(k, 4 - k)


def best_rotation(cell: tuple[int, int], target: tuple[int, int],
                  current_rot: int | None = None) -> int:
    """Rotation at ``cell`` that puts ``target`` closest to the centre of view.

    Ties (e.g. a diagonal) go to fewer turns from ``current_rot``, then to 0, 90, 180, 270.
    """
    def key(rot: int) -> tuple[float, int, int]:
        turns = 0 if current_rot is None else turns_between(current_rot, rot)
        return round(view_angle_deg(cell, target, rot), 9), turns, rot

    return min(ROTATIONS, key=key)


class WaypointGenerator:
    """Waypoints from the semantic map and the observation store (see the module docstring)."""

    def __init__(self, semantic_map: SemanticMap, store: SmallObjectStore,
                 config: WaypointConfig | None = None) -> None:
        self.semantic_map = semantic_map
        self.store = store
        self.config = config or WaypointConfig()

    # ----------------------------------------------------------------------------- helpers

    def check_class(self, object_type: str) -> None:
        """Raise :class:`UnknownClassError` for names that are not object classes."""
        known = self.config.known_types
        if not isinstance(object_type, str) or not object_type:
            raise UnknownClassError(f'not an object class: {object_type!r}')
        if known is not None:
            if object_type not in known and map_type(object_type) not in known:
                raise UnknownClassError(f'unknown object class {object_type!r}')
        elif not _TYPE_NAME.match(object_type) or object_type in STRUCTURE_TYPES:
            raise UnknownClassError(
                f'unknown object class {object_type!r} (expected an ALFRED CamelCase type, '
                f'not structure)')

    def backup_steps(self, object_type: str) -> int:
        """Back-up steps the rule asks for ``object_type`` (0 when backing up is disabled)."""
        if not self.config.use_backup:
            return 0
        steps = self.config.backup_steps
        return int(steps.get(object_type, steps.get(map_type(object_type),
                                                    self.config.default_backup_steps)))

    # ------------------------------------------------------------------------ per source

    def from_object_map(self, object_type: str, agent_pose: MapPose | None = None,
                        navigable: np.ndarray | None = None, target: str | None = None,
                        blocked: Collection[tuple[int, int, int]] = ()) -> Waypoint:
        """Object-map waypoint of a large class (steps 1-3 of the module docstring).

        ``blocked``: ``(row, col, rot)`` states whose MoveAhead is known to fail (reachability).

        Raises :class:`NotObservedError` (class not on the map) or :class:`NoPathError` (no
        reachable navigable cell).
        """
        nav = self.semantic_map.navigable() if navigable is None else np.asarray(navigable, bool)
        tied = self.semantic_map.max_cells(object_type, self.config.min_map_confidence)
        candidates = nav.copy()
        candidates[tied[:, 0], tied[:, 1]] = False
        path_cost = None
        if agent_pose is not None:
            path_cost = cost_to_go(nav, agent_pose, blocked).min(axis=0)
            candidates &= np.isfinite(path_cost)
        cells = np.argwhere(candidates)
        if len(cells) == 0:
            where = 'reachable from the agent ' if agent_pose is not None else ''
            raise NoPathError(f'no navigable cell {where}to approach {object_type} at '
                              f'{tuple(int(v) for v in tied[0])}')
        obj, approach = _nearest_pair(tied, cells, path_cost)
        current_rot = None if agent_pose is None else agent_pose[2]
        rot = best_rotation(approach, obj, current_rot)
        requested = self.backup_steps(object_type)
        used, cell = self._back_up(approach, rot, requested, nav, path_cost)
        angle = view_angle_deg(approach, obj, rot)
        reason = (f'{object_type}: most confident map cell {obj} '
                  f'(conf {self.semantic_map.channel(object_type)[obj]:.2f}); nearest navigable '
                  f'cell {approach} (distance {math.dist(approach, obj):.2f} cells); facing '
                  f'{rot} deg puts it {angle:.0f} deg off the view centre; backed up {used} of '
                  f'{requested} step(s) to {cell}')
        if used < requested:
            reason += ' (further cells behind are not navigable)'
        return Waypoint(target or object_type, object_type, 'object_map', cell[0], cell[1], rot,
                        reason, object_cell=obj, approach_cell=approach,
                        backup_requested=requested, backup_used=used)

    @staticmethod
    def _back_up(approach: tuple[int, int], rot: int, steps: int, nav: np.ndarray,
                 path_cost: np.ndarray | None) -> tuple[int, tuple[int, int]]:
        """Largest ``k <= steps`` whose back-up segment is navigable (and reachable)."""
        fr, fc = forward_vector(rot)
        ok_steps = 0
        for m in range(1, steps + 1):
            r, c = approach[0] - m * fr, approach[1] - m * fc
            if not (0 <= r < nav.shape[0] and 0 <= c < nav.shape[1]) or not nav[r, c]:
                break
            if path_cost is not None and not np.isfinite(path_cost[r, c]):
                break
            ok_steps = m
        return ok_steps, (approach[0] - ok_steps * fr, approach[1] - ok_steps * fc)

    def from_instance_masks(self, object_type: str, target: str | None = None) -> Waypoint:
        """Waypoint at the best sighting of ``object_type``; :class:`NotObservedError` if none."""
        obs = self.store.best(object_type)
        if obs is None:
            raise NotObservedError(
                f'{object_type} was never detected with confidence >= {self.store.tau}')
        r, c, rot = obs.map_pose
        reason = (f'{object_type}: largest confident mask ({obs.area} px, conf '
                  f'{obs.confidence:.2f}) seen from {tuple(obs.map_pose)} at horizon '
                  f'{obs.horizon_deg}')
        return Waypoint(target or object_type, object_type, 'instance_mask', r, c, rot, reason,
                        horizon_hint=obs.horizon_deg, mask_area=obs.area,
                        confidence=obs.confidence)

    def for_class(self, object_type: str, agent_pose: MapPose | None = None,
                  navigable: np.ndarray | None = None, target: str | None = None,
                  blocked: Collection[tuple[int, int, int]] = ()) -> Waypoint:
        """Waypoint of one class by the configured sources (no container fallback)."""
        cfg = self.config
        errors: list[MappingError] = []
        large = is_large(object_type)
        if large and cfg.use_object_map:
            try:
                return self.from_object_map(object_type, agent_pose, navigable, target, blocked)
            except (NotObservedError, NoPathError) as exc:
                errors.append(exc)
        masks_allowed = cfg.use_instance_masks and (
            not large or not cfg.use_object_map or cfg.large_fallback_to_masks)
        if masks_allowed:
            try:
                wp = self.from_instance_masks(object_type, target)
                if errors:
                    wp = _with_notes(wp, [str(e) for e in errors])
                return wp
            except NotObservedError as exc:
                errors.append(exc)
        if not errors:
            sources = 'the object map' if large else 'instance-mask sightings'
            errors.append(NotObservedError(
                f'{object_type}: no waypoint source enabled ({sources} disabled)'))
        raise _combine(errors)

    # ----------------------------------------------------------------------------- main

    def waypoint(self, target: str, container: str | None = None,
                 agent_pose: MapPose | tuple[int, int, int] | None = None,
                 navigable: np.ndarray | None = None,
                 blocked: Collection[tuple[int, int, int]] = ()) -> Waypoint:
        """Waypoint of ``target``, falling back to ``container`` when the target has none.

        Args:
            target: object class from the target object parser.
            container: its container class, if any.
            agent_pose: the agent's map pose (used for reachability and tie-breaks).
            navigable: ``bool [G, G]`` override of the post-processed navigable map.
            blocked: ``(row, col, rot)`` states whose MoveAhead is known to fail.

        Raises:
            UnknownClassError: ``target`` or ``container`` is not an object class.
            NotObservedError: neither has any evidence on the map / in the store.
            NoPathError: there is evidence but no reachable place to stand.
        """
        self.check_class(target)
        if container is not None:
            self.check_class(container)
        pose = None if agent_pose is None else MapPose(*(int(v) for v in agent_pose))
        try:
            return self.for_class(target, pose, navigable, blocked=blocked)
        except (NotObservedError, NoPathError) as exc:
            if container is None or container == target:
                raise
            first = exc
        try:
            wp = self.for_class(container, pose, navigable, target=target, blocked=blocked)
        except (NotObservedError, NoPathError) as exc:
            raise _combine([first, exc]) from exc
        note = f'{target} has no waypoint ({first}); using its container {container}'
        return _with_notes(wp, [note], prefix=f'{target} -> container {container}. ')


def _nearest_pair(objects: np.ndarray, cells: np.ndarray, path_cost: np.ndarray | None
                  ) -> tuple[tuple[int, int], tuple[int, int]]:
    """(object cell, approach cell) minimizing (squared distance, view angle, path cost, order).

    ``objects`` ``[K, 2]`` are the equally most confident cells of the class (usually one),
    ``cells`` ``[N, 2]`` the candidate navigable cells. The view angle is the smallest angle
    between a heading and the direction to the object, ``atan(min(|dr|,|dc|) / max(...))``.
    """
    d = objects[None, :, :] - cells[:, None, :]  # [N, K, 2]
    d2 = (d ** 2).sum(axis=-1)
    a = np.abs(d)
    angle = np.arctan2(a.min(axis=-1), a.max(axis=-1))
    cost = (np.zeros(len(cells)) if path_cost is None
            else path_cost[cells[:, 0], cells[:, 1]])[:, None].repeat(len(objects), axis=1)
    n_idx, k_idx = np.meshgrid(np.arange(len(cells)), np.arange(len(objects)), indexing='ij')
    order = np.lexsort((k_idx.ravel(), n_idx.ravel(), cost.ravel(),
                        np.round(angle, 9).ravel(), d2.ravel()))
    n, k = int(n_idx.ravel()[order[0]]), int(k_idx.ravel()[order[0]])
    return (int(objects[k, 0]), int(objects[k, 1])), (int(cells[n, 0]), int(cells[n, 1]))


def _with_notes(wp: Waypoint, notes: list[str], prefix: str = '') -> Waypoint:
    return replace(wp, notes=(*wp.notes, *notes), reason=prefix + wp.reason)


def _combine(errors: list[MappingError]) -> MappingError:
    message = '; '.join(str(e) for e in errors)
    if any(isinstance(e, NoPathError) for e in errors):
        return NoPathError(message)
    return NotObservedError(message)


def known_type_set(types: Collection[str]) -> frozenset[str]:
    """A ``known_types`` set for :class:`WaypointConfig` (adds the map aliases' targets)."""
    return frozenset(types) | frozenset(map_type(t) for t in types)
