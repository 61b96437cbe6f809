"""The small-object observation store and the oracle detector."""

import numpy as np

from amslam_common.map_frame import WorldPose
from amslam_mapping.detector import OracleDetector
from amslam_mapping.observations import CameraFrame, Detection
from amslam_mapping.small_objects import SmallObjectStore


def mask(area, shape=(10, 10)):
    m = np.zeros(shape, dtype=bool)
    m.flat[:area] = True
    return m


def test_keeps_largest_confident_mask():
    s = SmallObjectStore(tau=0.8)
    s.observe((18, 18, 0), 30, [Detection('Apple', mask(5), 0.9)], step=1)
    s.observe((17, 18, 0), 45, [Detection('Apple', mask(20), 0.79)], step=2)  # below tau
    s.observe((16, 18, 90), 15, [Detection('Apple', mask(12), 0.8)],
              world_pose=WorldPose(1.0, 2.0, 90), step=3)
    s.observe((15, 18, 90), 15, [Detection('Apple', mask(12), 1.0)], step=4)  # tie: keep first
    best = s.best('Apple')
    assert best is not None
    assert (best.map_pose, best.horizon_deg, best.area, best.confidence, best.step) == (
        (16, 18, 90), 15, 12, 0.8, 3)
    assert best.world_pose == (1.0, 2.0, 90)
    assert s.best('Mug') is None
    assert 'Apple' in s and 'Mug' not in s


def test_multiple_detections_and_aliases():
    s = SmallObjectStore()
    improved = s.observe((18, 18, 0), 30, [
        Detection('Mug', mask(3), 0.95), Detection('Mug', mask(7), 0.9),
        Detection('SinkBasin', mask(30), 0.99), Detection('Knife', mask(0), 1.0)])
    assert improved == ['Mug', 'SinkBasin']
    assert s.best('Mug').area == 7
    assert s.best('Sink').object_type == 'SinkBasin'  # large alias lookup
    assert s.best('Knife') is None  # empty mask ignored
    s.reset()
    assert len(s) == 0


def test_oracle_detector_gt_masks():
    ids = np.zeros((4, 6), dtype=np.int32)
    ids[:, :2] = 1   # floor
    ids[:2, 2:] = 7  # apple
    ids[2:, 2:] = 9  # fridge
    det = OracleDetector({1: 'Floor', 7: 'Apple|1.0|0.9|-0.5', 9: ('Fridge|2|0|1', 'Fridge')})
    out = {d.object_type: d for d in det.detect(CameraFrame(30, instance_ids=ids))}
    assert set(out) == {'Apple', 'Fridge'}
    assert out['Apple'].area == 8 and out['Apple'].confidence == 1.0
    assert out['Apple'].object_id == 'Apple|1.0|0.9|-0.5'
    np.testing.assert_array_equal(out['Fridge'].mask, ids == 9)
    sliced = OracleDetector({3: 'Apple|1.0|0.9|-0.5|AppleSliced_2'})
    ids2 = np.full((2, 2), 3, dtype=np.int32)
    assert sliced.detect(CameraFrame(0, instance_ids=ids2))[0].object_type == 'AppleSliced'
