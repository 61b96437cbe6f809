"""The segmenter as a plug-in: the ``learned`` detector and the ``learned`` mask source are built
from their registries, read nothing but the RGB image, and load torch only when chosen."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from amslam_interaction.execution_node import ExecutionParameters
from amslam_interaction.learned_masks import LearnedMaskSource, centre_distance, pick_instance
from amslam_interaction.parts import MASK_SOURCES, ORACLE_SERVICES, needs_camera, services_of
from amslam_mapping.detector import DETECTORS
from amslam_mapping.mapping_node import MappingParameters
from amslam_mapping.observations import CameraFrame, Detection
from amslam_mapping.segmenter.classes import N_CLASSES
from amslam_mapping.segmenter.detector import LearnedDetector
from amslam_mapping.segmenter.inference import Segmenter, save_checkpoint
from amslam_mapping.segmenter.model import SegmenterConfig, SegmenterNet
from amslam_mapping.segmenter.postprocess import PRIOR_CALIBRATION


@pytest.fixture(scope='module')
def tiny_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An untrained small network, saved as a checkpoint (the plumbing, not the weights)."""
    torch.manual_seed(0)
    net = SegmenterNet(SegmenterConfig(N_CLASSES, (8, 8, 8, 8, 8), 128))
    path = tmp_path_factory.mktemp('seg') / 'tiny.pt'
    save_checkpoint(path, net, PRIOR_CALIBRATION)
    return path


def frame_rgb(size: int = 300) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.integers(0, 256, (size, size, 3), dtype=np.uint8)


def test_learned_detector_builds_from_the_registry_and_reads_only_rgb(
        tiny_checkpoint: Path) -> None:
    params = MappingParameters(detector='learned', detector_checkpoint=str(tiny_checkpoint))
    detector = DETECTORS.create('learned', params)
    assert isinstance(detector, LearnedDetector)
    assert detector.needs_ground_truth is False
    frame = CameraFrame(30, frame_rgb())
    assert frame.depth_m is None and frame.instance_ids is None
    for det in detector.detect(frame):
        assert det.mask.shape == (300, 300) and det.mask.dtype == bool and det.mask.any()
        assert 0.0 <= det.confidence <= 1.0 and det.object_id is None
    with pytest.raises(ValueError, match='rgb'):
        detector.detect(CameraFrame(30))


def test_detector_parameter_and_choices() -> None:
    assert 'learned' in DETECTORS.names()
    assert MappingParameters().detector_checkpoint == ''


@pytest.mark.slow
def test_the_segmenter_is_loaded_only_when_the_learned_parts_are_chosen() -> None:
    code = ('import sys, amslam_mapping.detector, amslam_interaction.parts, '
            'amslam_interaction.execution_node; print("torch" in sys.modules); '
            'import amslam_mapping.mapping_node; '
            'print(any(m.startswith("amslam_mapping.segmenter.") for m in sys.modules))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ['False', 'False']


def test_learned_mask_source_calls_no_oracle_service() -> None:
    assert services_of(MASK_SOURCES, 'learned') == ()
    assert needs_camera(MASK_SOURCES, 'learned') and not needs_camera(MASK_SOURCES, 'oracle')
    params = ExecutionParameters(subgoal_source='parser', mask_source='learned')
    assert not set(params.services()) & set(ORACLE_SERVICES)
    assert ExecutionParameters().mask_checkpoint == ''


class FakeWiring:
    """What the factory reads of execution_node."""

    def __init__(self, checkpoint: str) -> None:
        self.checkpoint = checkpoint
        self.image: tuple[int, np.ndarray] | None = (7, frame_rgb())

    def latest_image(self) -> tuple[int, np.ndarray] | None:
        return self.image

    def mask_checkpoint(self) -> str:
        return self.checkpoint

    def mask_min_confidence(self) -> float:
        return 0.3

    def mask_zoom(self) -> float:
        return 2.0

    def mask_query(self) -> float:
        return 0.25


def test_learned_mask_source_builds_from_the_registry(tiny_checkpoint: Path) -> None:
    wiring = FakeWiring(str(tiny_checkpoint))
    source = MASK_SOURCES.create('learned', wiring)
    assert isinstance(source, LearnedMaskSource)
    det = source.mask('Apple')
    assert det is None or det.mask.shape == (300, 300)
    wiring.image = None
    assert source.mask('Apple') is None and source.last_message == 'no camera image'


def square(top: int, left: int, side: int = 20, size: int = 100) -> np.ndarray:
    mask = np.zeros((size, size), dtype=bool)
    mask[top:top + side, left:left + side] = True
    return mask


def test_pick_instance_prefers_confident_masks_near_the_centre() -> None:
    corner = Detection('Mug', square(0, 0), 0.9)
    centre = Detection('Mug', square(40, 40), 0.85)
    other = Detection('Cup', square(40, 40), 0.99)
    weak = Detection('Mug', square(40, 40), 0.1)
    assert pick_instance([corner, centre, other, weak], 'Mug') is centre
    assert pick_instance([corner, weak], 'Mug') is corner
    assert pick_instance([weak], 'Mug') is None
    assert pick_instance([Detection('SinkBasin', square(40, 40), 0.9)], 'Sink') is not None
    assert centre_distance(square(40, 40)) < 0.05 < centre_distance(square(0, 0))


def test_mask_source_runs_the_detector_once_per_frame() -> None:
    calls = []

    def detect(rgb: np.ndarray) -> list[Detection]:
        calls.append(rgb.shape)
        return [Detection('Apple', square(40, 40), 0.9), Detection('Bowl', square(0, 0), 0.95)]

    frame: list[tuple[int, np.ndarray]] = [(1, np.zeros((100, 100, 3), np.uint8))]
    source = LearnedMaskSource(lambda: frame[0], detect)
    assert [d.object_type for d in source.detect(['Apple', 'Bowl', 'Mug'])] == ['Apple', 'Bowl']
    assert source.mask('Apple') is not None and source.mask('Mug') is None
    assert 'no Mug' in source.last_message
    assert len(calls) == 1
    frame[0] = (2, frame[0][1])
    source.mask('Apple')
    assert len(calls) == 2


def test_segmenter_load_names_a_missing_checkpoint(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match='train one'):
        Segmenter.load(tmp_path / 'none.pt')


def test_mask_source_takes_masks_down_to_its_least_confidence() -> None:
    weak = [Detection('Laptop', square(40, 40), 0.12)]
    frame = (1, np.zeros((100, 100, 3), np.uint8))
    strict = LearnedMaskSource(lambda: frame, lambda rgb: weak)
    assert strict.mask('Laptop') is None and 'confidence >= 0.3' in strict.last_message
    lenient = LearnedMaskSource(lambda: frame, lambda rgb: weak, min_confidence=0.1)
    det = lenient.mask('Laptop')
    assert det is not None and det.confidence == pytest.approx(0.12)
    with pytest.raises(ValueError, match='outside'):
        LearnedMaskSource(lambda: frame, lambda rgb: weak, min_confidence=1.5)
    assert ExecutionParameters().mask_min_confidence == 0.3


def test_the_zoomed_centre_is_segmented_again_and_its_masks_placed_in_the_frame() -> None:
    seen: list[tuple[int, ...]] = []

    def detect(rgb: np.ndarray) -> list[Detection]:
        seen.append(rgb.shape)
        mask = np.zeros(rgb.shape[:2], dtype=bool)
        mask[:5, :5] = True                  # the input's top-left corner
        return [Detection('KeyChain', mask, 0.5)]

    frame = (1, np.zeros((300, 300, 3), np.uint8))
    source = LearnedMaskSource(lambda: frame, detect, zoom=2.0)
    found = source.detect(['KeyChain'])
    assert seen == [(300, 300, 3), (150, 150, 3)] and len(found) == 2
    zoomed = found[1].mask
    assert zoomed.shape == (300, 300) and zoomed.sum() == 25 and zoomed[75:80, 75:80].all()
    with pytest.raises(ValueError, match='below 1'):
        LearnedMaskSource(lambda: frame, detect, zoom=0.5)
