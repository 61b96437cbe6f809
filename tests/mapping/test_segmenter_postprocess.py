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
    confidences,
    fit_calibration,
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
    feats = found.instances[0].features
    assert feats.shape == (len(FEATURES),)
    assert feats[0] == pytest.approx(0.75) and feats[-1] == 1.0 and feats[4] == 0.0
    conf = confidences(np.stack([feats, feats]), np.array([4.0, 0, 0, 0, 0, -1.0]))
    assert conf.shape == (2,) and np.all((conf >= 0) & (conf <= 1))
    assert conf[0] == pytest.approx(1 / (1 + np.exp(-(4 * 0.75 - 1))))


def test_fit_calibration_matches_the_frequencies() -> None:
    rng = np.random.default_rng(0)
    p = rng.uniform(0, 1, 4000)
    x = np.stack([p, np.ones_like(p)], axis=1)
    truth = 1 / (1 + np.exp(-(6 * p - 3)))
    y = rng.uniform(0, 1, len(p)) < truth
    w = fit_calibration(x, y)
    assert w == pytest.approx([6, -3], abs=0.6)
    report = calibration_report(confidences(x, w), y)
    assert report['ece'] < 0.05
    assert sum(b['count'] for b in report['bins']) == len(p)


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
