"""One object a mapping node drives per frame: local prediction, aggregation, sightings.

Per camera frame (after every executed action, and once at the start)::

    slam.observe(frame, map_pose)           # or world_pose=..., with start_world_pose given
    # at policy steps of the exploration phase:
    slam.mark_explored(map_pose); ego = slam.explored.egocentric()
    # at the end of exploration:
    slam.flush()

Frames taken at one ``(x, y, r)`` (the zigzag's 3 horizons) are grouped; when the agent leaves
that pose (or on :meth:`flush`) the group goes through the local predictor and the patch is
max-pooled into the semantic map. Every frame goes through the detector into the observation
store.
"""

from __future__ import annotations

from collections.abc import Sequence

from amslam_common.map_frame import MapPose, WorldPose, world_to_map

from .detector import Detector
from .explored_area import ExploredArea
from .frame_grouping import PoseFrameGrouper
from .local_predictor import LocalPredictor
from .neural_slam import MAX_POOLING, MapAgreement, SemanticMap
from .observations import CameraFrame, Detection
from .small_objects import DEFAULT_TAU, SmallObjectStore


class MappingPipeline:
    """Semantic map + explored area + observation store fed from frames.

    Args:
        predictor: local map predictor (oracle or learned).
        detector: instance detector (oracle or learned); None skips the observation store.
        start_world_pose: the episode start in the world frame, needed to pass world poses.
        tau: confidence threshold of the observation store.
        backend: ``'integer'`` or ``'stn'`` aggregation.
        agreement: the semantic map's agreement rule (default: the paper's max-pooling alone).
    """

    def __init__(self, predictor: LocalPredictor, detector: Detector | None = None,
                 start_world_pose: WorldPose | None = None, tau: float = DEFAULT_TAU,
                 backend: str = 'integer', agreement: MapAgreement = MAX_POOLING) -> None:
        self.predictor = predictor
        self.detector = detector
        self.start_world_pose = start_world_pose
        self.semantic_map = SemanticMap(backend=backend, agreement=agreement)
        self.explored = ExploredArea(backend=backend)
        self.store = SmallObjectStore(tau)
        self.grouper = PoseFrameGrouper()
        self.n_frames = 0

    def reset(self, start_world_pose: WorldPose | None = None) -> None:
        """New episode."""
        self.start_world_pose = start_world_pose
        self.semantic_map.reset()
        self.explored.reset()
        self.store.reset()
        self.grouper = PoseFrameGrouper()
        self.n_frames = 0

    def to_map(self, map_pose: MapPose | Sequence[int] | None,
               world_pose: WorldPose | None) -> MapPose:
        """The map pose, given directly or converted from ``world_pose``."""
        if map_pose is not None:
            return MapPose(*(int(v) for v in map_pose))
        if world_pose is None or self.start_world_pose is None:
            raise ValueError('give map_pose, or world_pose with start_world_pose set')
        return world_to_map(world_pose, self.start_world_pose)

    def observe(self, frame: CameraFrame, map_pose: MapPose | Sequence[int] | None = None,
                world_pose: WorldPose | None = None, step: int | None = None
                ) -> list[Detection]:
        """Feed one frame; returns its detections (empty without a detector)."""
        pose = self.to_map(map_pose, world_pose)
        done = self.grouper.add(pose, frame)
        if done is not None:
            self._predict(*done)
        detections: list[Detection] = []
        if self.detector is not None:
            detections = self.detector.detect(frame)
            self.store.observe(pose, frame.horizon_deg, detections, world_pose, step)
        self.n_frames += 1
        return detections

    def _predict(self, pose: MapPose, frames: list[CameraFrame]) -> None:
        self.semantic_map.update(pose, self.predictor.predict(frames))

    def current_map(self) -> SemanticMap:
        """The semantic map including the frames of the current pose, as a copy.

        The frames of the pose being collected are aggregated only when the agent leaves it
        (or on :meth:`flush`); this preview adds their prediction to a copy without committing
        it, so a consumer sees every frame up to the latest one. Max-pooling makes committing
        the full group later give the same map as this preview when the group is complete.
        """
        preview = self.semantic_map.copy()
        frames = self.grouper.current()
        if frames and self.grouper.pose is not None:
            preview.update(self.grouper.pose, self.predictor.predict(frames))
        return preview

    def flush(self) -> None:
        """Predict and aggregate the frames of the current pose (end of exploration)."""
        done = self.grouper.flush()
        if done is not None:
            self._predict(*done)

    def mark_explored(self, map_pose: MapPose | Sequence[int] | None = None,
                      world_pose: WorldPose | None = None) -> None:
        """Mark the single-step explored rectangle at a policy step's pose."""
        self.explored.update(self.to_map(map_pose, world_pose))
