"""The small-object observation store: where each class was seen best during exploration.

For a small class the paper does not estimate a 3D location: its waypoint is the pose
``(x, y, r, h)`` of the exploration step whose instance mask for that class, among the masks of
confidence ``>= tau``, had the largest area. The store keeps exactly that per class (it records
large classes too, for the "no object-map waypoints" ablation).

A learned detector may also give type-query regions (``Detection.query``: where the
segmenter's probability of a type stands out, with an uncalibrated score). They are kept apart,
by area alone, and stand in for a type only while no instance of it reached ``tau`` (not in the
paper: its Mask R-CNN finds the small objects as instances).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from amslam_common.map_frame import MapPose, WorldPose
from amslam_common.vocabulary import is_large, map_type

from .observations import Detection

DEFAULT_TAU = 0.8
"""Default confidence threshold ``tau_c`` for a mask to be considered (the paper's planner uses
0.8 for its mask scores, chosen on valid-unseen; the exploration store takes the same value)."""


@dataclass(frozen=True)
class ObjectObservation:
    """The best sighting of one class.

    Attributes:
        object_type: the detected type name (e.g. ``'Apple'``, ``'SinkBasin'``).
        map_pose: agent map pose ``(row, col, rot)`` at the sighting.
        horizon_deg: camera horizon at the sighting (deg, positive down).
        area: mask area, pixels.
        confidence: detector score.
        world_pose: agent world pose at the sighting, when the caller gave it.
        step: caller's step counter at the sighting, when given.
        object_id: instance id, when the detector knows it.
    """

    object_type: str
    map_pose: MapPose
    horizon_deg: int
    area: int
    confidence: float
    world_pose: WorldPose | None = None
    step: int | None = None
    object_id: str | None = None


class SmallObjectStore:
    """Per-class best observation (largest mask area with confidence ``>= tau``).

    Ties in area keep the earlier sighting. Keys are the detected type names; :meth:`best`
    also matches map aliases for large types (``'Sink'`` finds ``'SinkBasin'`` sightings).
    """

    def __init__(self, tau: float = DEFAULT_TAU) -> None:
        self.tau = tau
        self._best: dict[str, ObjectObservation] = {}
        self._queried: dict[str, ObjectObservation] = {}

    def reset(self) -> None:
        """Forget everything (new episode)."""
        self._best.clear()
        self._queried.clear()

    def observe(self, map_pose: MapPose | Sequence[int], horizon_deg: int,
                detections: Iterable[Detection], world_pose: WorldPose | None = None,
                step: int | None = None) -> list[str]:
        """Record one frame's detections; returns the types whose best sighting improved."""
        pose = MapPose(*(int(v) for v in map_pose))
        improved: list[str] = []
        for det in detections:
            query = det.query
            if det.confidence < self.tau and not query:
                continue
            area = det.area
            if area == 0:
                continue
            kept = self._queried if query else self._best
            current = kept.get(det.object_type)
            if current is not None and area <= current.area:
                continue
            kept[det.object_type] = ObjectObservation(
                det.object_type, pose, int(horizon_deg), area, float(det.confidence),
                world_pose, step, det.object_id)
            if det.object_type not in improved:
                improved.append(det.object_type)
        return improved

    def best(self, object_type: str) -> ObjectObservation | None:
        """Best sighting of ``object_type`` (None if never seen with confidence ``>= tau``,
        nor by a type query)."""
        if not is_large(object_type):
            found = self._best.get(object_type)
            return found if found is not None else self._queried.get(object_type)
        target = map_type(object_type)
        matches = [o for t, o in self._best.items() if map_type(t) == target] or [
            o for t, o in self._queried.items() if map_type(t) == target]
        if not matches:
            return None
        # Largest area; among equals the earliest-inserted (stable max).
        return max(matches, key=lambda o: o.area)

    def observations(self) -> list[ObjectObservation]:
        """The best sighting of every detected type, in first-seen order (the instances', then
        the type queries' of types no instance stands for)."""
        return [*self._best.values(),
                *(o for t, o in self._queried.items() if t not in self._best)]

    def restore(self, observations: Iterable[ObjectObservation]) -> None:
        """Replace the contents by ``observations`` (one per type, e.g. from a message)."""
        self._best = {}
        self._queried = {}
        for obs in observations:
            if obs.object_type in self._best:
                raise ValueError(f'two sightings of {obs.object_type}')
            self._best[obs.object_type] = obs

    def seen_types(self) -> list[str]:
        """Types with at least one recorded sighting, in first-seen order."""
        return [o.object_type for o in self.observations()]

    def __contains__(self, object_type: str) -> bool:
        return self.best(object_type) is not None

    def __len__(self) -> int:
        return len(self.observations())
