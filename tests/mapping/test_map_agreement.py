"""The semantic map's agreement rule: max-pooling kept only where the patches agree."""

from __future__ import annotations

import numpy as np
import pytest

from amslam_common.vocabulary import NAVIGABLE_CHANNEL, map_channel
from amslam_mapping.local_predictor import LOCAL_DEPTH, LOCAL_WIDTH, N_MAP_CHANNELS
from amslam_mapping.neural_slam import MapAgreement, SemanticMap
from amslam_mapping.pipeline import MappingPipeline

POSE = (18, 18, 0)
SOFA = map_channel('Sofa')


def _patch(nav: float, sofa: float = 0.0) -> np.ndarray:
    patch = np.zeros((N_MAP_CHANNELS, LOCAL_DEPTH, LOCAL_WIDTH), dtype=np.float32)
    patch[NAVIGABLE_CHANNEL] = nav
    assert SOFA is not None
    patch[SOFA, 2, 3] = sofa
    return patch


def _maps(agreement: MapAgreement) -> SemanticMap:
    m = SemanticMap(agreement=agreement)
    m.update(POSE, _patch(1.0, sofa=0.9))          # one confident guess ...
    for _ in range(4):
        m.update(POSE, _patch(0.1))                # ... that four later views contradict
    return m


def test_off_by_default_the_map_is_max_pooled() -> None:
    m = _maps(MapAgreement())
    assert not m.agreement.active
    assert m.confidences[NAVIGABLE_CHANNEL].max() == pytest.approx(1.0)
    assert m.navigable().any()
    assert m.channel('Sofa').max() == pytest.approx(0.9)


def test_a_contradicted_guess_falls_to_the_mean() -> None:
    m = _maps(MapAgreement(navigable=0.5, objects=0.2))
    nav = m.confidences[NAVIGABLE_CHANNEL]
    assert nav.max() == pytest.approx((1.0 + 4 * 0.1) / 5)
    assert not m.navigable().any()                 # the max-pooled map says navigable
    assert m.channel('Sofa').max() == pytest.approx(0.9 / 5)
    assert m.confidences[NAVIGABLE_CHANNEL, 0, 0] == 0.0   # never covered: still nothing


def test_an_agreed_cell_keeps_its_max_pooled_confidence() -> None:
    m = SemanticMap(agreement=MapAgreement(navigable=0.5, objects=0.2))
    m.update(POSE, _patch(1.0, sofa=0.9))
    m.update(POSE, _patch(0.6, sofa=0.1))          # means 0.8 and 0.5 reach the thresholds
    assert m.confidences[NAVIGABLE_CHANNEL].max() == pytest.approx(1.0)
    assert m.channel('Sofa').max() == pytest.approx(0.9)


def test_copy_reset_and_the_pipeline_preview_keep_the_rule() -> None:
    agreement = MapAgreement(navigable=0.5)
    m = _maps(agreement)
    twin = m.copy()
    np.testing.assert_array_equal(twin.confidences, m.confidences)
    twin.update(POSE, _patch(1.0))
    assert twin.confidences[NAVIGABLE_CHANNEL].max() > m.confidences[NAVIGABLE_CHANNEL].max()
    m.reset()
    assert m.confidences.max() == 0.0
    m.update(POSE, _patch(1.0))
    assert m.confidences[NAVIGABLE_CHANNEL].max() == pytest.approx(1.0)   # sums cleared too
    pipe = MappingPipeline(_FixedPredictor(), agreement=agreement)
    assert pipe.semantic_map.agreement == agreement


class _FixedPredictor:
    needs_ground_truth = False

    def predict(self, frames: object) -> np.ndarray:
        return _patch(1.0)


@pytest.mark.parametrize('bad', [-0.1, 1.5])
def test_thresholds_outside_0_1_are_refused(bad: float) -> None:
    with pytest.raises(ValueError, match='must lie in'):
        MapAgreement(navigable=bad)
