"""An action the simulator refuses for its mask is tried again on another instance of the type in
view (fake robot, no ROS)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from amslam_interaction.execution import (
    BAD_MASK,
    ExecutionConfig,
    ExecutionPhase,
    ExpertOutcome,
    StepOutcome,
)
from amslam_interaction.interaction_policy import MaskSource, OracleInteractionPolicy
from amslam_interaction.subgoal_source import Subgoal
from amslam_mapping.observations import Detection
from tests.interaction.test_execution import FakeRobot

EXPERT = ExpertOutcome(True, 'ok', ('MoveAhead',), 0.0, 0.25, 0, 30)
BREAD = [Subgoal(0, 'GotoLocation', 'Bread', 'DiningTable', source='task'),
         Subgoal(1, 'PickupObject', 'Bread', 'DiningTable', source='task')]


AREAS = {'Bread|far': 60, 'Bread|near': 20}


class Instances(MaskSource):
    """Two breads in view: the far one shows the larger mask. Records the exclusions asked."""

    def __init__(self, robot: FakeRobot) -> None:
        super().__init__()
        self.robot = robot
        self.excluded: list[tuple[str, ...]] = []

    def mask(self, object_type: str, prefer_object_id: str = '',
             exclude_object_ids: Sequence[str] = ()) -> Detection | None:
        self.excluded.append(tuple(exclude_object_ids))
        left = {k: a for k, a in AREAS.items()
                if k.startswith(object_type + '|') and k not in exclude_object_ids}
        if not left:
            self.last_message = f'no other {object_type} visible'
            return None
        best = max(left, key=left.__getitem__)
        self.robot.masks_of['last'] = best
        m = np.zeros((20, 20), dtype=bool)
        m.flat[:left[best]] = True
        return Detection(object_type, m, 1.0, best)


class ReachRobot(FakeRobot):
    """The far bread is out of reach: its pickup is refused for the mask (or, with
    ``refusal``, with another message)."""

    refusal = BAD_MASK + ': the best pickupable object under it, Bread|far, is 1.59 m away'

    def step(self, action: str, mask: np.ndarray | None = None) -> StepOutcome:
        out = super().step(action, mask)
        return out if out.success else replace(out, message=self.refusal)


def run(robot: ReachRobot, **config: object) -> tuple[Instances, list[str], int]:
    masks = Instances(robot)
    phase = ExecutionPhase(robot, masks, OracleInteractionPolicy(),
                           ExecutionConfig(navigation='expert', **config))  # type: ignore[arg-type]
    result = phase.run(BREAD)
    return masks, result.log, result.subgoals_completed


def far_refused(action: str, kind: str, h: int, robot: FakeRobot) -> bool:
    return kind != 'Bread|far'


def test_a_refused_mask_is_retried_on_the_next_instance() -> None:
    robot = ReachRobot(expert=EXPERT, interact=far_refused)
    masks, log, completed = run(robot)
    assert completed == 2, log
    assert masks.excluded[-1] == ('Bread|far',)
    assert robot.actions.count('PickupObject') == 2 and robot.s.failure_count == 1


def test_no_retry_when_switched_off_or_the_refusal_is_not_the_mask() -> None:
    robot = ReachRobot(expert=EXPERT, interact=far_refused)
    masks, _, completed = run(robot, instance_retries=0)
    assert completed == 1 and ('Bread|far',) not in masks.excluded
    robot = ReachRobot(expert=EXPERT, interact=far_refused)
    robot.refusal = 'PickupObject failed: already holding something'
    masks, _, completed = run(robot)
    assert completed == 1 and ('Bread|far',) not in masks.excluded


def test_retries_stop_when_no_other_instance_is_in_view() -> None:
    robot = ReachRobot(expert=EXPERT, interact=lambda *a: False)
    masks, log, completed = run(robot, instance_retries=5)
    assert completed == 1
    assert ('Bread|far', 'Bread|near') in masks.excluded  # asked, none left
    assert 'no other Bread mask' in log[1]
