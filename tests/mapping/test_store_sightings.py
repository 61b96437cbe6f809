"""Type-query sightings in the small-object store: a small type the arg-max instances miss
still gets a waypoint, and an instance of confidence >= tau always wins."""

from __future__ import annotations

import numpy as np
import pytest

from amslam_mapping.observations import CameraFrame, Detection
from amslam_mapping.segmenter.classes import CLASS_INDEX
from amslam_mapping.segmenter.detector import LearnedDetector
from amslam_mapping.segmenter.inference import FrameAnalysis
from amslam_mapping.small_objects import SmallObjectStore
from tests.mapping.test_segmenter_query import split_votes


def _mask(area: int) -> np.ndarray:
    m = np.zeros((10, 10), dtype=bool)
    m.flat[:area] = True
    return m


def _analysis(shape: tuple[int, int] = (20, 20)) -> FrameAnalysis:
    probs = split_votes()
    return FrameAnalysis([], probs, shape, classes=probs.argmax(axis=-1))


def test_sightings_find_every_type_that_stands_out() -> None:
    analysis = _analysis()
    found = {d.object_type: d for d in analysis.sightings(
        [CLASS_INDEX[t] for t in ('Mug', 'Cup', 'Apple')], 0.25, 4)}
    assert set(found) == {'Mug', 'Cup'}            # no pixel votes for Mug, yet it is found
    mug = found['Mug']
    assert mug.query and mug.mask.shape == (20, 20)
    assert mug.area == 9 * 4                       # 3 x 3 at 10 px -> 6 x 6 at 20 px
    assert mug.confidence == pytest.approx(0.30)
    assert analysis.sightings([CLASS_INDEX['Mug']], 0.25, 10) == []   # 9 px only
    # the faint mug lies where Floor wins the arg-max: not among the pixels searched
    (mug,) = analysis.sightings([CLASS_INDEX['Mug']], 0.05, 1)
    assert mug.area == 9 * 4
    with pytest.raises(ValueError, match='kept no probabilities'):
        FrameAnalysis([], None, (20, 20)).sightings([1], 0.1, 1)
    with pytest.raises(ValueError, match='arg-max class map'):
        FrameAnalysis([], split_votes(), (20, 20)).sightings([1], 0.1, 1)


def test_a_query_sighting_stands_in_until_a_confident_instance_comes() -> None:
    store = SmallObjectStore(tau=0.8)
    store.observe((5, 5, 0), 30, [Detection('Mug', _mask(20), 0.3, query=True),
                                  Detection('Mug', _mask(50), 0.5)])     # instance below tau
    best = store.best('Mug')
    assert best is not None and best.map_pose == (5, 5, 0) and best.area == 20
    store.observe((6, 6, 90), 15, [Detection('Mug', _mask(30), 0.2, query=True)])
    best = store.best('Mug')
    assert best is not None and best.map_pose == (6, 6, 90)   # a larger query region
    store.observe((7, 7, 180), 45, [Detection('Mug', _mask(5), 0.9)])
    best = store.best('Mug')
    assert best is not None and best.map_pose == (7, 7, 180)  # the instance wins, small or not
    store.observe((8, 8, 0), 0, [Detection('Mug', _mask(90), 0.4, query=True)])
    assert store.best('Mug').map_pose == (7, 7, 180)          # type: ignore[union-attr]
    assert store.seen_types() == ['Mug'] and len(store) == 1
    store.observe((1, 1, 0), 0, [Detection('Apple', _mask(9), 0.2, query=True)])
    assert [o.object_type for o in store.observations()] == ['Mug', 'Apple']
    # a large type: the query sighting is the fallback when no instance reached tau
    store.observe((2, 2, 0), 0, [Detection('SinkBasin', _mask(40), 0.3, query=True)])
    assert store.best('Sink').map_pose == (2, 2, 0)           # type: ignore[union-attr]
    store.observe((3, 3, 0), 0, [Detection('SinkBasin', _mask(10), 0.85)])
    assert store.best('Sink').map_pose == (3, 3, 0)           # type: ignore[union-attr]
    store.reset()
    assert store.best('Mug') is None and len(store) == 0


class _FakeSegmenter:
    def __init__(self) -> None:
        self.calls: list[str] = []

    def detect(self, rgb: np.ndarray) -> list[Detection]:
        self.calls.append('detect')
        return []

    def analyse(self, rgb: np.ndarray) -> FrameAnalysis:
        self.calls.append('analyse')
        probs = split_votes()
        return FrameAnalysis([Detection('Cup', _mask(9), 0.9)], probs, (10, 10),
                             classes=probs.argmax(axis=-1))


def test_the_learned_detector_adds_sightings_only_when_asked() -> None:
    frame = CameraFrame(30, np.zeros((10, 10, 3), dtype=np.uint8))
    fake = _FakeSegmenter()
    assert LearnedDetector(fake, 0.0).detect(frame) == []       # type: ignore[arg-type]
    out = LearnedDetector(fake, 0.25).detect(frame)             # type: ignore[arg-type]
    assert fake.calls == ['detect', 'analyse']
    assert out[0].object_type == 'Cup' and not out[0].query
    assert {d.object_type for d in out[1:]} == {'Mug', 'Cup', 'Bowl'}
    assert all(d.query for d in out[1:])
    with pytest.raises(ValueError, match='sighting_query'):
        LearnedDetector(fake, 1.5)                               # type: ignore[arg-type]
