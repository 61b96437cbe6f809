"""The offline evaluation's closed-loop options: stop thresholds and the selection floor plans.

The graph stops the module at its checkpoint's p(Stop) threshold, so the closed loop does too by
default; several thresholds can be compared side by side, and `--selection` keeps the rollouts
on alfred_train's selection floor plans (where checkpoints and thresholds are chosen).
"""

from __future__ import annotations

import pytest

from amslam_learning.exploration.offline_eval import (
    policy_name,
    selection_trajectories,
    stop_thresholds,
)


def test_stop_thresholds_read_numbers_the_checkpoints_and_argmax() -> None:
    assert stop_thresholds('checkpoint', 0.2) == {'checkpoint': 0.2}
    assert stop_thresholds('checkpoint', None) == {'checkpoint': None}
    assert stop_thresholds('argmax, 0.3,0.5', 0.2) == {'argmax': None, '0.3': 0.3, '0.5': 0.5}


@pytest.mark.parametrize('spec', ['', 'often', '0', '1.5'])
def test_a_bad_stop_threshold_is_refused(spec: str) -> None:
    with pytest.raises(ValueError):
        stop_thresholds(spec, 0.2)


def test_rows_are_named_by_threshold_only_when_several_are_compared() -> None:
    assert policy_name('full', 'checkpoint', 1) == 'full'
    assert policy_name('full', '0.3', 2) == 'full@0.3'


def test_the_selection_floor_plans_are_train_floor_plans() -> None:
    with pytest.raises(ValueError, match='alfred_train'):
        selection_trajectories('alfred_dev_unseen')
