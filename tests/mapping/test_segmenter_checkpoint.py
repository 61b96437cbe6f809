"""The shipped segmenter checkpoint: its sidecar, its size, and its metrics on a small fixed
sample of alfred_dev_unseen frames committed beside this test (``segmenter_dev_sample.npz``:
frames of held-out floor plans, written by ``python -m amslam_mapping.segmenter sample``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from amslam_mapping.segmenter.data import Frames
from amslam_mapping.segmenter.evaluation import evaluate
from amslam_mapping.segmenter.inference import SHIPPED_CHECKPOINT, Segmenter

SAMPLE = Path(__file__).parent / 'data' / 'segmenter_dev_sample.npz'
# Measured on the sample with the shipped checkpoint of 2026-12-22 (11,814 steps, the per-group
# calibration): mIoU 0.185, AP50 large 0.158, small 0.098 (docs/segmenter.md), less a margin for
# floating-point differences between machines; the checkpoint before it (4,569 steps, fitted
# again with the same calibration: 0.090, 0.118, 0.016) fails them. The colour-only baseline's
# mIoU on alfred_dev_unseen is 0.017.
FLOORS = {'miou': 0.15, 'ap50_large': 0.13, 'ap50_small': 0.05}
COLOUR_BASELINE_MIOU = 0.017


@pytest.fixture(scope='module')
def report() -> dict[str, Any]:
    with np.load(SAMPLE) as data:
        frames = Frames(data['rgb'], data['targets'], data['ids'],
                        [str(p) for p in data['floor_plans']])
    return evaluate(Segmenter.load(), frames).report()


def test_the_checkpoint_is_shipped_with_its_sidecar() -> None:
    assert SHIPPED_CHECKPOINT.is_file()
    assert SHIPPED_CHECKPOINT.stat().st_size <= 20 * 2 ** 20
    sidecar = json.loads(SHIPPED_CHECKPOINT.with_suffix('.json').read_text())
    for key in ('command', 'data', 'seed', 'metrics', 'time'):
        assert key in sidecar, key
    assert sidecar['data']['config']['split'] == 'alfred_train'
    assert sidecar['data']['shards']


def test_the_sample_is_small_and_held_out() -> None:
    assert SAMPLE.stat().st_size <= 2 ** 20
    with np.load(SAMPLE) as data:
        plans = set(str(p) for p in data['floor_plans'])
    assert plans <= {'FloorPlan7', 'FloorPlan201', 'FloorPlan309', 'FloorPlan408'}


def test_metrics_on_the_fixed_dev_sample(report: dict[str, Any]) -> None:
    for key, floor in FLOORS.items():
        assert report[key] is not None and report[key] >= floor, (key, report[key])
    assert report['miou'] > COLOUR_BASELINE_MIOU
    assert report['per_type']['CounterTop']['iou'] > 0.2  # the large surfaces are found


def test_confidences_are_probabilities(report: dict[str, Any]) -> None:
    cal = report['calibration']
    assert cal['predictions'] > 0
    assert all(0.0 <= b['low'] < b['high'] <= 1.0 for b in cal['bins'])
    assert 0.0 <= cal['ece'] <= 0.25


def _right_type_under(mask: np.ndarray, ids: np.ndarray, types: dict[int, int],
                      wanted: int) -> bool:
    """Whether the instance the simulator would take for ``mask`` (best IoU) is of ``wanted``."""
    best, best_iou = None, 0.0
    for iid in types:
        inst = ids == iid
        iou = float((mask & inst).sum() / (mask | inst).sum())
        if iou > best_iou:
            best, best_iou = iid, iou
    return best is not None and types[best] == wanted


def test_the_type_query_finds_small_objects_the_instances_miss() -> None:
    """Per frame of the sample and small type in it (>= 20 px): does the mask source's mask
    point at an object of that type? Measured with the shipped checkpoint: 14 of 38 with the
    type query (mask_query 0.05), 4 of 38 from the arg-max instances alone."""
    from amslam_interaction.learned_masks import QUERY_THRESHOLD, LearnedMaskSource
    from amslam_mapping.segmenter.classes import CLASS_NAMES, SMALL_CLASSES

    seg = Segmenter.load()
    hits = {'instances': 0, 'query': 0}
    asked = 0
    with np.load(SAMPLE) as data:
        rgb, targets, ids = data['rgb'], data['targets'], data['ids']
    for k in range(len(rgb)):
        classes = targets[k] & np.uint8(0x7F)
        types = {int(i): int(np.bincount(classes[ids[k] == i]).argmax())
                 for i in np.unique(ids[k]) if i != 0}
        small = {c for i, c in types.items() if c in SMALL_CLASSES and (ids[k] == i).sum() >= 20}
        frame = (k, rgb[k])
        sources = {'instances': LearnedMaskSource(lambda f=frame: f, seg.detect),
                   'query': LearnedMaskSource(lambda f=frame: f, seg.detect,
                                              analyse=seg.analyse,
                                              query_threshold=QUERY_THRESHOLD)}
        for c in small:
            asked += 1
            for name, source in sources.items():
                det = source.mask(CLASS_NAMES[c])
                hits[name] += det is not None and _right_type_under(det.mask, ids[k], types, c)
    assert asked == 38
    assert hits['query'] >= 12 and hits['query'] >= 2 * hits['instances'], hits
