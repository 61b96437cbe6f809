"""Approaching an instance refused for its mask (out of reach), then trying again (fake robot,
no ROS)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import pytest

from amslam_interaction.approach import (
    AHEAD,
    LEFT,
    RIGHT,
    ReachEstimate,
    approach_actions,
    centroid,
)
from amslam_interaction.execution import (
    BAD_MASK,
    ExecutionConfig,
    ExecutionPhase,
    ExpertOutcome,
    PlanOutcome,
    StepOutcome,
    WaypointInfo,
)
from amslam_interaction.interaction_policy import MaskSource, OracleInteractionPolicy
from amslam_interaction.subgoal_source import Subgoal
from amslam_mapping.observations import Detection
from tests.interaction.test_execution import FakeRobot

CLOCK = (0.0, 3.0)  # an alarm clock 3 m north of the start, straight ahead
TASK = [Subgoal(0, 'GotoLocation', 'AlarmClock', 'Desk'),
        Subgoal(1, 'PickupObject', 'AlarmClock', 'Desk')]
WP = WaypointInfo(18, 18, 0, -1000, 'instance_mask', 'a small sighting')


def _mask(col: float, area: int = 40, size: int = 30) -> np.ndarray:
    m = np.zeros((size, size), dtype=bool)
    c = int(col * size)
    side = max(1, int(math.sqrt(area)))
    m[10:10 + side, max(0, c - side // 2):c + (side + 1) // 2] = True
    return m


def test_steering_by_the_mask_centroid() -> None:
    assert approach_actions(_mask(0.5)) == AHEAD
    assert approach_actions(_mask(0.1)) == LEFT
    assert approach_actions(_mask(0.9)) == RIGHT
    row, col = centroid(_mask(0.5, area=16))
    assert 0.3 < row < 0.5 and abs(col - 0.5) < 0.05
    with pytest.raises(ValueError):
        centroid(np.zeros((4, 4), dtype=bool))


def test_the_distance_from_the_growth_of_the_mask() -> None:
    est = ReachEstimate(first_area=100)
    est.moved(AHEAD, 100)
    assert est.distance_m() is None and not est.within_reach()   # no growth: no estimate
    est.moved(LEFT, 150)                                         # a sidestep is not closer
    est.moved(AHEAD, 400)                                        # 2 straight moves, r = 2
    assert est.straight_moves == 2
    assert est.distance_m() == pytest.approx(0.5) and est.within_reach()
    far = ReachEstimate(first_area=100)
    far.moved(AHEAD, 121)                                        # r = 1.1: 2.75 m, 2.5 left
    assert far.distance_m() == pytest.approx(2.5) and not far.within_reach()


class Distance(MaskSource):
    """The clock's mask: area 4000 / d^2 px, in the middle of the view."""

    def __init__(self, robot: FakeRobot) -> None:
        super().__init__()
        self.robot = robot

    def mask(self, object_type: str, prefer_object_id: str = '',
             exclude_object_ids: Sequence[str] = ()) -> Detection | None:
        if object_type != 'AlarmClock' or 'AlarmClock|1' in exclude_object_ids:
            self.last_message = f'no other {object_type} visible'
            return None
        self.robot.masks_of['last'] = object_type
        area = round(4000 / distance(self.robot) ** 2)
        m = np.zeros((100, 100), dtype=bool)
        m.flat[4000:4000 + area] = True    # rows 40-44: the middle third, mid-height
        return Detection(object_type, m, 1.0, 'AlarmClock|1')


def distance(robot: FakeRobot) -> float:
    return math.hypot(CLOCK[0] - robot.s.x, CLOCK[1] - robot.s.y)


class ReachRobot(FakeRobot):
    def step(self, action: str, mask: np.ndarray | None = None) -> StepOutcome:
        out = super().step(action, mask)
        if out.success or action in ('MoveAhead', 'LookUp', 'LookDown'):
            return out
        return replace(out, message=f'{BAD_MASK}: AlarmClock|1 is {distance(self):.2f} m away')


def reach(action: str, kind: str, h: int, robot: FakeRobot) -> bool:
    return distance(robot) <= 1.5


def run(robot: FakeRobot, **config: object) -> tuple[list[str], int]:
    phase = ExecutionPhase(robot, Distance(robot), OracleInteractionPolicy(),
                           ExecutionConfig(**config))  # type: ignore[arg-type]
    result = phase.run(TASK)
    return result.log, result.subgoals_completed


def test_it_walks_up_to_the_object_and_tries_again_once_within_reach() -> None:
    robot = ReachRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())], interact=reach)
    log, completed = run(robot)
    assert completed == 2, log
    pickups = [k for k, a in enumerate(robot.actions) if a == 'PickupObject']
    assert len(pickups) == 2                                   # refused at 3 m, then done
    between = robot.actions[pickups[0] + 1:pickups[1]]
    assert between == ['MoveAhead'] * 7                        # 3 m -> 1.25 m (<= 1.4)
    assert robot.s.failure_count == 1
    assert 'approach AlarmClock (7 move(s), estimated 1.25 m away)' in log[1]


def test_blocked_ahead_it_tries_from_there() -> None:
    robot = ReachRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())], interact=reach,
                       blocked={(0, 7)})                       # a desk 1.75 m ahead
    log, completed = run(robot)
    assert completed == 2, log         # 6 moves: 1.5 m away, estimated 1.5 (> 1.4); blocked
    assert robot.actions.count('MoveAhead') == 7 and robot.s.failure_count == 2
    assert 'approach AlarmClock (7 move(s), blocked ahead)' in log[1]


def test_one_approach_per_subgoal_and_none_with_expert_navigation() -> None:
    robot = ReachRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())], interact=reach,
                       blocked={(0, 2)})                       # stuck 2.5 m away
    log, completed = run(robot)
    assert completed == 1 and robot.actions.count('MoveAhead') == 2, log
    # every pickup refused (each horizon tried, one of them after the approach) + the block
    assert robot.s.failure_count == robot.actions.count('PickupObject') + 1 >= 3
    expert = ReachRobot(expert=ExpertOutcome(True, 'ok', (), 0.0, 0.0, 0, 30), interact=reach)
    log, completed = run(expert, navigation='expert')
    assert completed == 1 and 'MoveAhead' not in expert.actions, log
    off = ReachRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())], interact=reach)
    log, completed = run(off, approach_moves=0)
    assert completed == 1 and 'MoveAhead' not in off.actions and 'approach' not in log[1]
