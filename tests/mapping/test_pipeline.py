"""The mapping pipeline groups frames per pose and feeds predictor, map and store."""

import numpy as np
import pytest

from amslam_common.map_frame import WorldPose
from amslam_common.vocabulary import NAVIGABLE_CHANNEL
from amslam_mapping.detector import Detector
from amslam_mapping.frame_grouping import PoseFrameGrouper
from amslam_mapping.local_predictor import LocalPredictor
from amslam_mapping.observations import CameraFrame, Detection
from amslam_mapping.pipeline import MappingPipeline


class CountingPredictor(LocalPredictor):
    def __init__(self):
        self.calls = []

    def predict(self, frames):
        self.check_frames(frames)
        self.calls.append([f.horizon_deg for f in frames])
        p = np.zeros((21, 10, 7), dtype=np.float32)
        p[NAVIGABLE_CHANNEL, 9, 3] = 1.0
        return p


class OneApple(Detector):
    def detect(self, frame):
        m = np.zeros((4, 4), dtype=bool)
        m.flat[: frame.horizon_deg // 15] = True
        return [Detection('Apple', m, 0.9)]


def test_frames_grouped_per_pose_and_latest_per_horizon():
    g = PoseFrameGrouper()
    assert g.add((18, 18, 0), CameraFrame(30)) is None
    assert g.add((18, 18, 0), CameraFrame(45)) is None
    assert g.add((18, 18, 0), CameraFrame(30)) is None
    assert g.add((18, 18, 0), CameraFrame(15)) is None
    pose, frames = g.add((17, 18, 0), CameraFrame(15))
    assert pose == (18, 18, 0) and [f.horizon_deg for f in frames] == [45, 30, 15]
    g.add((17, 18, 0), CameraFrame(30))
    g.add((17, 18, 0), CameraFrame(45))
    g.add((17, 18, 0), CameraFrame(60))  # a 4th horizon evicts the oldest
    assert [f.horizon_deg for f in g.flush()[1]] == [30, 45, 60]
    assert g.flush() is None


def test_pipeline_per_step():
    pred = CountingPredictor()
    slam = MappingPipeline(pred, OneApple(), start_world_pose=WorldPose(1.0, 1.0, 90))
    for pose, h in [((18, 18, 0), 30), ((18, 18, 0), 45), ((18, 18, 0), 30), ((18, 18, 0), 15),
                    ((17, 18, 0), 15), ((17, 18, 0), 30), ((17, 18, 0), 45)]:
        slam.observe(CameraFrame(h), map_pose=pose, step=slam.n_frames)
    assert pred.calls == [[45, 30, 15]]
    slam.flush()
    assert pred.calls[-1] == [15, 30, 45]
    nav = slam.semantic_map.navigable_confidence()
    assert nav[18, 18] == 1 and nav[17, 18] == 1 and nav.sum() == 2
    best = slam.store.best('Apple')
    assert best.horizon_deg == 45 and best.map_pose == (18, 18, 0) and best.step == 1
    # World poses: one cell east of a start facing east is one row up.
    slam.observe(CameraFrame(30), world_pose=WorldPose(1.25, 1.0, 90))
    assert slam.grouper.pose == (17, 18, 0)
    slam.mark_explored(world_pose=WorldPose(1.25, 1.0, 90))
    assert slam.explored.egocentric()[18, 18] == 2
    slam.reset()
    with pytest.raises(ValueError):
        slam.observe(CameraFrame(30), world_pose=WorldPose(0.0, 0.0, 0))
