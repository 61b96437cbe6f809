"""The learned mask source: interaction masks from the trained segmenter on the camera image.

For a requested type (the planned waypoint's target, or the receptacle / appliance of an
interaction step) the segmenter runs on the newest ``/camera/image_raw`` frame (once per frame,
whatever the number of types asked about) and the instance of that type (map aliases count:
Sink finds SinkBasin) with the best score is returned: its confidence, less a penalty growing
with the distance of its centroid from the image centre (the agent faces what the waypoint was
chosen for). Instances below ``min_confidence`` (the node's ``mask_min_confidence``, default
:data:`MIN_CONFIDENCE`) are never returned. The planned instance id
(``prefer_object_id``) is ground truth and is ignored: nothing here reads the simulator. Each
detection of a frame is named ``segment:<stamp>:<k>``, so that an instance an interaction failed
on (``exclude_object_ids``) is passed over; since a failed action is a step and brings a new
frame, a mask named there that was returned on an earlier frame also passes over every detection
overlapping it (IoU >= :data:`SAME_MASK_IOU`): the same object seen again.

**Type query** (``query_threshold`` > 0, the node's ``mask_query``): when no instance of the
type reaches ``min_confidence``, the segmenter's softmax is asked for the type itself
(:meth:`amslam_mapping.segmenter.inference.FrameAnalysis.query`: the components where the
summed probability of its classes reaches the threshold) and the component with the best mean
probability less the centre penalty is returned. An arg-max instance needs the type to win every
pixel; a mug whose pixels split their votes between Mug, Cup and Bowl has none, while its Mug
probability still stands out where it is.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from amslam_mapping.observations import Detection
from amslam_planning.horizon_search import matches_target

from .interaction_policy import MaskSource

MIN_CONFIDENCE = 0.3
"""Masks less confident than this are not used for an interaction."""
QUERY_THRESHOLD = 0.05
"""The node's default ``mask_query``: chosen on the segmenter's held-out train floor plans
(Table 5's subgoal evaluation of 40 alfred_train trajectories there, 404 subgoals: overall
success 13.9 % without the query, 67.3 % at 0.05, 61.9 % at 0.1, 55.0 % at 0.15, 42.1 % at
0.25, 64.9 % at 0.02)."""
SAME_MASK_IOU = 0.5
"""A detection overlapping an excluded mask of an earlier frame this much is the same object."""
REMEMBERED_MASKS = 64
"""Masks returned lately, kept so that an exclusion can name one of an earlier frame."""
CENTRE_WEIGHT = 0.5
"""Score penalty of a mask whose centroid lies in an image corner (linear in the distance)."""

ImageFetch = Callable[[], tuple[int, np.ndarray] | None]
Detect = Callable[[np.ndarray], list[Detection]]
Analyse = Callable[[np.ndarray], Any]
"""``analyse(rgb) -> FrameAnalysis`` (``amslam_mapping.segmenter.inference.Segmenter``)."""


def query_classes(object_type: str) -> list[int]:
    """The segmenter's instance classes that count for ``object_type`` (map aliases too:
    Sink asks for SinkBasin), the type's own class first."""
    from amslam_mapping.segmenter.classes import CLASS_NAMES, INSTANCE_CLASSES

    found = [k for k in INSTANCE_CLASSES if matches_target(CLASS_NAMES[k], object_type)]
    return sorted(found, key=lambda k: CLASS_NAMES[k] != object_type)


def mask_iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two bool masks of one shape (0 when both are empty)."""
    if a.shape != b.shape:
        return 0.0
    union = int(np.count_nonzero(a | b))
    return float(np.count_nonzero(a & b)) / union if union else 0.0


def centre_distance(mask: np.ndarray) -> float:
    """Distance of the mask's centroid from the image centre, 0 (centre) to 1 (a corner)."""
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return 1.0
    h, w = mask.shape
    dy = (rows.mean() - (h - 1) / 2) / (h / 2)
    dx = (cols.mean() - (w - 1) / 2) / (w / 2)
    return float(min(np.hypot(dx, dy) / np.sqrt(2.0), 1.0))


def centre_detections(detect: Detect, rgb: np.ndarray, zoom: float) -> list[Detection]:
    """The detections of the frame's centre, ``1 / zoom`` of its width and height, seen at the
    detector's full input size (small objects ``zoom`` times larger, as from nearer), with their
    masks placed back in the whole frame."""
    height, width = rgb.shape[:2]
    rows, cols = max(1, round(height / zoom)), max(1, round(width / zoom))
    top, left = (height - rows) // 2, (width - cols) // 2
    out = []
    for det in detect(np.ascontiguousarray(rgb[top:top + rows, left:left + cols])):
        mask = np.zeros((height, width), dtype=bool)
        mask[top:top + rows, left:left + cols] = det.mask
        out.append(replace(det, mask=mask))
    return out


def pick_instance(detections: Iterable[Detection], object_type: str,
                  min_confidence: float = MIN_CONFIDENCE,
                  centre_weight: float = CENTRE_WEIGHT,
                  exclude_object_ids: Sequence[str] = ()) -> Detection | None:
    """The detection of ``object_type`` with the best ``confidence - centre_weight * distance``
    among those of at least ``min_confidence`` and not named in ``exclude_object_ids`` (None
    if there is none)."""
    best, best_score = None, -np.inf
    for det in detections:
        if not matches_target(det.object_type, object_type) or det.confidence < min_confidence:
            continue
        if det.object_id is not None and det.object_id in exclude_object_ids:
            continue
        score = det.confidence - centre_weight * centre_distance(det.mask)
        if score > best_score:
            best, best_score = det, score
    return best


class LearnedMaskSource(MaskSource):
    """Masks from a detector on the newest camera image (see the module docstring).

    Args:
        fetch: ``fetch() -> (stamp_ns, rgb uint8 [H, W, 3])`` of the newest frame, or None.
        detect: ``detect(rgb) -> list[Detection]`` (the segmenter).
    """

    name = 'learned'

    def __init__(self, fetch: ImageFetch, detect: Detect,
                 min_confidence: float = MIN_CONFIDENCE, zoom: float = 1.0,
                 analyse: Analyse | None = None, query_threshold: float = 0.0) -> None:
        super().__init__()
        if not 0.0 <= min_confidence <= 1.0:
            raise ValueError(f'min_confidence {min_confidence} outside [0, 1]')
        if zoom < 1.0:
            raise ValueError(f'zoom {zoom} below 1')
        if not 0.0 <= query_threshold < 1.0:
            raise ValueError(f'query_threshold {query_threshold} outside [0, 1)')
        if query_threshold > 0.0 and analyse is None:
            raise ValueError('a type query (query_threshold > 0) needs analyse')
        self.fetch = fetch
        self.detector = detect
        self.analyser = analyse
        self.min_confidence = min_confidence
        self.zoom = zoom
        self.query_threshold = query_threshold
        self._stamp: int | None = None
        self._detections: list[Detection] = []
        self._analysis: Any = None
        self._queried: dict[str, list[Detection]] = {}
        self._returned: OrderedDict[str, np.ndarray] = OrderedDict()

    def _current(self) -> list[Detection] | None:
        frame = self.fetch()
        if frame is None:
            self.last_message = 'no camera image'
            return None
        stamp, rgb = frame
        if stamp != self._stamp:
            if self.query_threshold > 0.0 and self.analyser is not None:
                self._analysis = self.analyser(rgb)
                found = list(self._analysis.detections)
            else:
                found = self.detector(rgb)
            self._queried = {}
            if self.zoom > 1.0:
                found = found + centre_detections(self.detector, rgb, self.zoom)
            self._detections = [replace(d, object_id=f'segment:{stamp}:{k}')
                                for k, d in enumerate(found)]
            self._stamp = stamp
        return self._detections

    def mask(self, object_type: str, prefer_object_id: str = '',
             exclude_object_ids: Sequence[str] = ()) -> Detection | None:
        detections = self._current()
        if detections is None:
            return None
        excluded = [self._returned[i] for i in exclude_object_ids if i in self._returned]
        det = pick_instance(self._passed(detections, object_type, excluded), object_type,
                            self.min_confidence, exclude_object_ids=exclude_object_ids)
        if det is None and self.query_threshold > 0.0:
            det = pick_instance(self._passed(self._query(object_type), object_type, excluded),
                                object_type, self.query_threshold,
                                exclude_object_ids=exclude_object_ids)
            if det is not None:
                self.last_message = (f'segmenter: no {object_type} instance of confidence >= '
                                     f'{self.min_confidence}; type query: mean probability '
                                     f'{det.confidence:.2f}')
                return self._remember(det)
        if det is None:
            seen = sorted({d.object_type for d in detections})
            self.last_message = (f'segmenter: no {object_type} of confidence >= '
                                 f'{self.min_confidence} (sees {", ".join(seen) or "nothing"})')
            return None
        self.last_message = f'segmenter: {det.object_type} confidence {det.confidence:.2f}'
        return self._remember(det)

    def _remember(self, det: Detection) -> Detection:
        if det.object_id is not None:
            self._returned[det.object_id] = det.mask
            self._returned.move_to_end(det.object_id)
            while len(self._returned) > REMEMBERED_MASKS:
                self._returned.popitem(last=False)
        return det

    @staticmethod
    def _passed(detections: list[Detection], object_type: str,
                excluded: list[np.ndarray]) -> list[Detection]:
        """The detections of ``object_type`` that overlap none of the ``excluded`` masks."""
        return [d for d in detections if matches_target(d.object_type, object_type)
                and all(mask_iou(d.mask, m) < SAME_MASK_IOU for m in excluded)]

    def _query(self, object_type: str) -> list[Detection]:
        """The type query's components of the current frame (cached per type and frame)."""
        if object_type not in self._queried:
            found = self._analysis.query(query_classes(object_type), self.query_threshold)
            self._queried[object_type] = [
                replace(d, object_id=f'segment:{self._stamp}:q:{object_type}:{k}')
                for k, d in enumerate(found)]
        return self._queried[object_type]

    def detect(self, object_types: Iterable[str]) -> list[Detection]:
        """Every detection of the types (the horizon search scores the largest confident one)."""
        detections = self._current() or []
        types = list(object_types)
        return [d for d in detections if any(matches_target(d.object_type, t) for t in types)]


def from_wiring(wiring: Any) -> MaskSource:
    """The factory of ``mask_source: learned`` (``wiring``: :class:`~.parts.ExecutionWiring`):
    the segmenter of ``wiring.mask_checkpoint()`` ('' = shipped) on ``wiring.latest_image()``,
    masks of at least ``wiring.mask_min_confidence()``, the centre also seen ``wiring.mask_zoom()``
    times larger, the type query at ``wiring.mask_query()`` (0: off)."""
    from amslam_mapping.segmenter.inference import Segmenter

    segmenter = Segmenter.load(wiring.mask_checkpoint() or None)
    return LearnedMaskSource(wiring.latest_image, segmenter.detect,
                             wiring.mask_min_confidence(), wiring.mask_zoom(),
                             segmenter.analyse, wiring.mask_query())
