"""The segmenter's type query: the softmax asked for one type, and the learned mask source
falling back on it when no arg-max instance of the type is confident enough."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from amslam_interaction.execution_node import ExecutionParameters
from amslam_interaction.learned_masks import QUERY_THRESHOLD, LearnedMaskSource, query_classes
from amslam_mapping.observations import Detection
from amslam_mapping.segmenter.classes import CLASS_INDEX, CLASS_NAMES, N_CLASSES
from amslam_mapping.segmenter.inference import FrameAnalysis, Segmenter, save_checkpoint
from amslam_mapping.segmenter.model import SegmenterConfig, SegmenterNet
from amslam_mapping.segmenter.postprocess import PRIOR_CALIBRATION


def split_votes(size: int = 10) -> np.ndarray:
    """Probabilities ``[size, size, C]``: Floor everywhere, except a 3 x 3 mug at rows 2-4,
    cols 2-4 whose pixels vote Cup 0.36, Bowl 0.34, Mug 0.30 (no pixel's arg-max is Mug), and
    a 2 x 2 faint mug (0.1) at rows 7-8, cols 7-8."""
    p = np.zeros((size, size, N_CLASSES), dtype=np.float32)
    p[..., CLASS_INDEX['Floor']] = 1.0
    for r in range(2, 5):
        for c in range(2, 5):
            p[r, c] = 0.0
            p[r, c, CLASS_INDEX['Cup']] = 0.36
            p[r, c, CLASS_INDEX['Bowl']] = 0.34
            p[r, c, CLASS_INDEX['Mug']] = 0.30
    p[7:9, 7:9] = 0.0
    p[7:9, 7:9, CLASS_INDEX['Mug']] = 0.1
    p[7:9, 7:9, CLASS_INDEX['Floor']] = 0.9
    return p


def test_the_query_finds_a_type_no_pixel_votes_for() -> None:
    probs = split_votes()
    assert not (probs.argmax(-1) == CLASS_INDEX['Mug']).any()
    analysis = FrameAnalysis([], probs, (20, 20))
    found = analysis.query(query_classes('Mug'), threshold=0.25)
    assert len(found) == 1
    det = found[0]
    assert det.object_type == 'Mug' and det.confidence == pytest.approx(0.30)
    assert det.mask.shape == (20, 20) and det.mask.sum() == 36 and det.mask[4:10, 4:10].all()
    both = analysis.query(query_classes('Mug'), threshold=0.05)
    assert sorted(round(d.confidence, 2) for d in both) == [0.1, 0.3]
    assert analysis.query(query_classes('Mug'), threshold=0.4) == []
    # the Cup and Bowl votes summed: one class list, one component
    assert analysis.query([CLASS_INDEX['Cup'], CLASS_INDEX['Bowl']], 0.5)[0].confidence \
        == pytest.approx(0.70)
    with pytest.raises(ValueError, match='no probabilities'):
        FrameAnalysis([], None, (20, 20)).query([CLASS_INDEX['Mug']], 0.05)


def test_query_classes_count_the_map_aliases_and_put_the_type_first() -> None:
    assert CLASS_NAMES[query_classes('Mug')[0]] == 'Mug'
    assert 'SinkBasin' in [CLASS_NAMES[k] for k in query_classes('Sink')]
    assert query_classes('Floor') == []        # structure is never an instance


class FakeAnalyser:
    """``analyse(rgb)`` over fixed detections and probabilities, counting its calls."""

    def __init__(self, detections: list[Detection], probs: np.ndarray) -> None:
        self.detections, self.probs, self.calls = detections, probs, 0

    def __call__(self, rgb: np.ndarray) -> FrameAnalysis:
        self.calls += 1
        return FrameAnalysis(list(self.detections), self.probs, rgb.shape[:2])


def test_the_mask_source_falls_back_on_the_query_only_without_a_confident_instance() -> None:
    frame = [(1, np.zeros((20, 20, 3), np.uint8))]
    cup = np.zeros((20, 20), dtype=bool)
    cup[4:10, 4:10] = True
    analyser = FakeAnalyser([Detection('Cup', cup, 0.9), Detection('Mug', cup, 0.1)],
                            split_votes())
    source = LearnedMaskSource(lambda: frame[0], lambda rgb: [], analyse=analyser,
                               query_threshold=0.25)
    det = source.mask('Mug')
    assert det is not None and det.confidence == pytest.approx(0.30)
    assert 'type query' in source.last_message and det.object_id is not None
    # a confident instance wins over the query
    cup_det = source.mask('Cup')
    assert cup_det is not None and cup_det.confidence == pytest.approx(0.9)
    assert 'type query' not in source.last_message
    # a component an interaction failed on is passed over
    assert source.mask('Mug', exclude_object_ids=[det.object_id]) is None
    assert analyser.calls == 1
    frame[0] = (2, frame[0][1])
    source.mask('Mug')
    assert analyser.calls == 2
    # off: the old behaviour, the weak Mug instance refused
    plain = LearnedMaskSource(lambda: frame[0], lambda rgb: analyser.detections)
    assert plain.mask('Mug') is None and 'confidence >= 0.3' in plain.last_message


def test_the_query_needs_an_analyser_and_a_threshold_below_one() -> None:
    frame = (1, np.zeros((20, 20, 3), np.uint8))
    with pytest.raises(ValueError, match='needs analyse'):
        LearnedMaskSource(lambda: frame, lambda rgb: [], query_threshold=0.1)
    with pytest.raises(ValueError, match='outside'):
        LearnedMaskSource(lambda: frame, lambda rgb: [], analyse=lambda rgb: None,
                          query_threshold=1.0)
    assert ExecutionParameters().mask_query == QUERY_THRESHOLD == 0.05


def test_analyse_keeps_the_softmax_of_the_pass_detect_makes(tmp_path: Path) -> None:
    torch.manual_seed(0)
    net = SegmenterNet(SegmenterConfig(N_CLASSES, (8, 8, 8, 8, 8), 128))
    path = tmp_path / 'tiny.pt'
    save_checkpoint(path, net, PRIOR_CALIBRATION)
    seg = Segmenter.load(path)
    rgb = np.random.default_rng(1).integers(0, 256, (300, 300, 3), dtype=np.uint8)
    analysis = seg.analyse(rgb)
    assert analysis.probabilities is None and analysis.logits is not None  # taken when asked
    analysis.query(query_classes('Apple'), 0.5)
    assert analysis.probabilities is not None
    assert analysis.probabilities.shape == (128, 128, N_CLASSES)
    np.testing.assert_allclose(analysis.probabilities.sum(-1), 1.0, atol=1e-4)
    plain = seg.detect(rgb)
    assert [(d.object_type, d.confidence) for d in plain] == [
        (d.object_type, d.confidence) for d in analysis.detections]
    for det in analysis.query(query_classes('Apple'), 0.005):
        assert det.mask.shape == (300, 300) and det.mask.any()


def test_a_mask_an_interaction_failed_on_is_passed_over_on_the_next_frames() -> None:
    """A failed action is a step and brings a new frame: the detections are named again, and
    the object whose mask was refused must not come back under its new name."""
    far = np.zeros((20, 20), dtype=bool)
    far[2:6, 2:6] = True
    near = np.zeros((20, 20), dtype=bool)
    near[12:18, 12:18] = True
    frame = [(1, np.zeros((20, 20, 3), np.uint8))]
    # the far book is the more confident one, nearer the centre
    books = [Detection('Book', far, 0.9), Detection('Book', near, 0.5)]
    source = LearnedMaskSource(lambda: frame[0], lambda rgb: list(books))
    first = source.mask('Book')
    assert first is not None and first.mask is not None and first.mask[3, 3]
    frame[0] = (2, frame[0][1])                   # the failed PickupObject: a new frame
    again = source.mask('Book', exclude_object_ids=[first.object_id or ''])
    assert again is not None and again.mask[14, 14] and again.object_id != first.object_id
    # without the exclusion the far one is chosen again
    assert source.mask('Book').mask[3, 3]


def test_the_subgoal_eval_chooses_on_the_segmenter_held_out_floor_plans() -> None:
    from amslam_interaction.interaction_transformer.alfred_subgoal_eval import (
        MaskSettings,
        floor_plan_filter,
    )
    from amslam_mapping.segmenter.data import VALIDATION_FLOOR_PLANS

    assert floor_plan_filter('') == frozenset()
    assert floor_plan_filter('segmenter-validation') == frozenset(VALIDATION_FLOOR_PLANS)
    assert floor_plan_filter('FloorPlan1, segmenter-validation') == {
        'FloorPlan1', *VALIDATION_FLOOR_PLANS}
    # the dev_unseen floor plans are never among those the choice is made on
    assert not {'FloorPlan7', 'FloorPlan201', 'FloorPlan309', 'FloorPlan408'} \
        & set(VALIDATION_FLOOR_PLANS)
    assert MaskSettings().query == ExecutionParameters().mask_query
    assert MaskSettings().min_confidence == ExecutionParameters().mask_min_confidence
