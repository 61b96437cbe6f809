"""The segmenter's post-processing, targets and metrics on hand-made maps (no network)."""

from __future__ import annotations

import numpy as np
import pytest

from amslam_mapping.segmenter.classes import (
    BOUNDARY_BIT,
    CLASS_INDEX,
    INSTANCE_CLASSES,
    N_CLASSES,
    SMALL_CLASSES,
)
from amslam_mapping.segmenter.data import boundary_flags, pack_targets
from amslam_mapping.segmenter.evaluation import (
    Accumulator,
    average_precision,
    calibration_report,
    match_frame,
)
from amslam_mapping.segmenter.postprocess import (
    FEATURES,
    MIN_GROUP_SAMPLES,
    SMALL_FEATURE,
    confidences,
    fit_calibration,
    fit_logistic,
    instances_from_maps,
    resize_labels,
)

CABINET, MUG, WALL = CLASS_INDEX['Cabinet'], CLASS_INDEX['Mug'], CLASS_INDEX['Wall']
INSTANCE = np.zeros(N_CLASSES, dtype=bool)
INSTANCE[list(INSTANCE_CLASSES)] = True
SMALL = np.zeros(N_CLASSES, dtype=bool)
SMALL[list(SMALL_CLASSES)] = True


def two_cabinets(size: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Class map with two touching Cabinets (cols 4-15 and 16-27) on a wall; their ids."""
    classes = np.full((size, size), WALL, dtype=np.int64)
    classes[8:24, 4:28] = CABINET
    ids = np.ones((size, size), dtype=np.uint16)
    ids[8:24, 4:16] = 2
    ids[8:24, 16:28] = 3
    return classes, ids


def maps(classes: np.ndarray, boundary: np.ndarray | None = None, prob: float = 0.9
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    top = np.full(classes.shape, prob, dtype=np.float32)
    bnd = np.zeros(classes.shape, dtype=np.float32) if boundary is None else boundary
    return classes, top, bnd.astype(np.float32)


def test_touching_instances_split_only_at_a_boundary() -> None:
    classes, _ = two_cabinets()
    merged = instances_from_maps(*maps(classes), INSTANCE, SMALL)
    assert [(i.class_index, i.area) for i in merged.instances] == [(CABINET, 16 * 24)]
    seam = np.zeros(classes.shape, dtype=np.float32)
    seam[8:24, 15:17] = 0.9
    split = instances_from_maps(*maps(classes, seam), INSTANCE, SMALL)
    assert sorted(i.area for i in split.instances) == [16 * 12, 16 * 12]
    # every Cabinet pixel (the seam too) belongs to exactly one instance, nothing else does
    assert np.array_equal(split.labels > 0, classes == CABINET)


def test_structure_is_never_an_instance_and_tiny_blobs_are_dropped() -> None:
    classes = np.full((16, 16), WALL, dtype=np.int64)
    classes[2, 2] = MUG
    classes[8:11, 8:11] = MUG
    found = instances_from_maps(*maps(classes), INSTANCE, SMALL, min_area=2)
    assert [(i.class_index, i.area) for i in found.instances] == [(MUG, 9)]
    assert found.labels[2, 2] == 0 and (found.labels[8:11, 8:11] == 1).all()


def test_a_component_made_only_of_boundary_pixels_is_kept() -> None:
    classes = np.full((16, 16), WALL, dtype=np.int64)
    classes[4:8, 4:8] = MUG
    boundary = np.zeros((16, 16), dtype=np.float32)
    boundary[4:8, 4:8] = 0.95
    found = instances_from_maps(*maps(classes, boundary), INSTANCE, SMALL)
    assert len(found.instances) == 1 and found.instances[0].area == 16


def test_features_and_confidences() -> None:
    classes, _ = two_cabinets()
    found = instances_from_maps(*maps(classes, prob=0.75), INSTANCE, SMALL)
    feats = dict(zip(FEATURES, found.instances[0].features, strict=True))
    assert feats['mean_prob'] == pytest.approx(0.75) and feats['bias'] == 1.0
    assert feats['is_small'] == 0.0 and feats['log_area'] == pytest.approx(np.log1p(16 * 24))
    # the merged cabinets fill their 16 x 24 box, 1.5 times as wide as high, off the edge
    assert feats['fill'] == pytest.approx(1.0) and feats['touches_border'] == 0.0
    assert feats['abs_log_aspect'] == pytest.approx(np.log(1.5))
    x = np.stack([found.instances[0].features] * 2)
    x[1, SMALL_FEATURE] = 1.0
    weights = np.zeros((2, len(FEATURES)))
    weights[0, 0], weights[0, 5] = 4.0, -1.0   # large types: 4 * mean_prob - 1
    weights[1, 5] = 2.0                        # small types: 2
    conf = confidences(x, weights)
    assert conf == pytest.approx([1 / (1 + np.exp(-(4 * 0.75 - 1))), 1 / (1 + np.exp(-2.0))])
    with pytest.raises(ValueError, match='calibration weights of shape'):
        confidences(x, np.array([4.0, 0, 0, 0, 0, -1.0]))  # one row of the earlier 6 features


def test_shape_features_tell_an_l_shaped_mask_from_a_rectangle() -> None:
    classes = np.full((32, 32), WALL, dtype=np.int64)
    classes[0:10, 0:4] = CABINET          # an L: a column and a bar, touching the corner
    classes[6:10, 4:20] = CABINET
    found = instances_from_maps(*maps(classes), INSTANCE, SMALL)
    feats = dict(zip(FEATURES, found.instances[0].features, strict=True))
    assert feats['fill'] == pytest.approx((40 + 64) / (10 * 20))
    assert feats['touches_border'] == 1.0


def _features(p: np.ndarray, small: np.ndarray) -> np.ndarray:
    x = np.zeros((len(p), len(FEATURES)))
    x[:, 0], x[:, SMALL_FEATURE], x[:, FEATURES.index('bias')] = p, small, 1.0
    return x


def test_fit_calibration_matches_the_frequencies_of_each_group() -> None:
    rng = np.random.default_rng(0)
    p = rng.uniform(0, 1, 8000)
    small = (rng.uniform(0, 1, len(p)) < 0.5).astype(float)
    # the same mean probability means less for a small type than for a large one
    z = np.where(small > 0, 6 * p - 4.5, 6 * p - 3)
    y = rng.uniform(0, 1, len(p)) < 1 / (1 + np.exp(-z))
    x = _features(p, small)
    w = fit_calibration(x, y)
    assert w.shape == (2, len(FEATURES))
    assert w[0, [0, 5]] == pytest.approx([6, -3], abs=0.6)
    assert w[1, [0, 5]] == pytest.approx([6, -4.5], abs=0.6)
    report = calibration_report(confidences(x, w), y)
    assert report['ece'] < 0.05
    assert sum(b['count'] for b in report['bins']) == len(p)


def test_a_group_without_enough_masks_takes_the_pooled_weights() -> None:
    rng = np.random.default_rng(1)
    p = rng.uniform(0, 1, 2000)
    small = np.zeros(len(p))
    small[:MIN_GROUP_SAMPLES - 1] = 1.0
    y = rng.uniform(0, 1, len(p)) < p
    w = fit_calibration(_features(p, small), y)
    assert np.array_equal(w[1], fit_logistic(_features(p, small), y))


def test_boundary_targets_mark_only_seams_of_one_type() -> None:
    classes, ids = two_cabinets()
    flags = boundary_flags(ids, classes.astype(np.uint8))
    assert flags[8:24, 15:17].all()
    assert flags.sum() == 16 * 2  # the Cabinet / Wall edges are type changes, not seams
    tables = [np.array([0, WALL, CABINET, CABINET], dtype=np.uint8)]
    packed = pack_targets(ids[None], tables, np.zeros(1, dtype=np.int64))
    assert np.array_equal(packed[0] & (BOUNDARY_BIT - 1), classes)
    assert np.array_equal((packed[0] & BOUNDARY_BIT) > 0, flags)


def test_matching_and_average_precision() -> None:
    classes, ids = two_cabinets()
    labels = np.zeros(classes.shape, dtype=np.int32)
    labels[8:24, 4:16] = 1            # exactly the first Cabinet
    labels[8:24, 16:20] = 2           # a third of the second: IoU 1/3
    labels[0:2, 0:2] = 3              # a Mug on the wall
    match = match_frame(labels, np.array([CABINET, CABINET, MUG]), ids, classes)
    assert match.correct.tolist() == [True, False, False]
    assert sorted(match.gt_classes.tolist()) == [CABINET, CABINET]
    assert average_precision(np.array([0.9, 0.5]), np.array([True, False]), 2) == 0.5
    assert average_precision(np.array([0.5, 0.9]), np.array([True, False]), 1) == 0.5
    assert average_precision(np.zeros(0), np.zeros(0, dtype=bool), 3) == 0.0
    acc = Accumulator()
    acc.add_pixels(classes, classes)
    acc.add_match(match, np.array([0.9, 0.4, 0.3]))
    report = acc.report()
    assert report['per_type']['Cabinet']['ap50'] == 0.5
    assert report['per_type']['Cabinet']['iou'] == 1.0 and report['miou'] == 1.0


def test_resize_labels_nearest() -> None:
    labels = np.zeros((128, 128), dtype=np.int32)
    labels[64:, 64:] = 3
    big = resize_labels(labels, 300, 300)
    assert big.shape == (300, 300) and set(np.unique(big)) == {0, 3}
    assert big[299, 299] == 3 and big[0, 0] == 0
