"""The execution-phase state machine against a fake robot (no ROS)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pytest

from amslam_common.map_frame import MapPose, WorldPose, world_to_map
from amslam_interaction.execution import (
    ExecutionConfig,
    ExecutionPhase,
    ExecutionResult,
    ExpertOutcome,
    PlanOutcome,
    Robot,
    RobotError,
    RobotState,
    StepOutcome,
    WaypointInfo,
)
from amslam_interaction.interaction_policy import MaskSource, OracleInteractionPolicy
from amslam_interaction.subgoal_source import Subgoal
from amslam_mapping.observations import Detection
from amslam_planning.horizon_search import random_horizon

NAV = ('MoveAhead', 'RotateLeft', 'RotateRight')
START = WorldPose(0.0, 0.0, 0)


@dataclass
class FakeRobot(Robot):
    """A grid agent: moves/rotations/looks as the simulator does, interactions scripted.

    ``interact(action, object_type, horizon, robot) -> bool`` decides interactions; ``blocked``
    cells make MoveAhead fail; ``plans`` are handed out in order (the last one repeats).
    """

    interact: Callable[[str, str, int, FakeRobot], bool] = lambda *a: True
    plans: list[PlanOutcome] = field(default_factory=list)
    expert: ExpertOutcome | list[ExpertOutcome] | None = None
    blocked: set[tuple[int, int]] = field(default_factory=set)
    s: RobotState = field(default_factory=lambda: RobotState(0.0, 0.0, 0, 30))
    actions: list[str] = field(default_factory=list)
    plan_calls: list[tuple[str, str, MapPose]] = field(default_factory=list)
    blocked_calls: list[tuple[tuple[int, int, int], ...]] = field(default_factory=list)
    expert_calls: list[tuple[int, int, bool, int]] = field(default_factory=list)
    masks_of: dict[str, str] = field(default_factory=dict)  # action index -> mask type

    def state(self) -> RobotState:
        return self.s

    def world_to_map(self, x: float, y: float, rotation: int) -> MapPose:
        return world_to_map(WorldPose(x, y, rotation), START)

    def step(self, action: str, mask: np.ndarray | None = None) -> StepOutcome:
        self.actions.append(action)
        ok, s = True, self.s
        if action == 'MoveAhead':
            dx, dy = {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}[s.rotation]
            cell = (round(s.x / 0.25) + dx, round(s.y / 0.25) + dy)
            ok = cell not in self.blocked
            if ok:
                s = replace(s, x=cell[0] * 0.25, y=cell[1] * 0.25)
        elif action in ('RotateLeft', 'RotateRight'):
            s = replace(s, rotation=(s.rotation + (90 if action == 'RotateRight' else -90)) % 360)
        elif action in ('LookUp', 'LookDown'):
            h = s.horizon + (15 if action == 'LookDown' else -15)
            ok = -30 <= h <= 60
            if ok:
                s = replace(s, horizon=h)
        else:
            assert mask is not None and mask.dtype == bool and mask.any()
            ok = self.interact(action, self.masks_of.get('last', ''), s.horizon, self)
            if ok and action == 'PickupObject':   # hands, as the simulator keeps them
                kind = self.masks_of.get('last', '') or 'Object'
                s = replace(s, held_type=kind.split('|')[0], held_id=kind)
            elif ok and action == 'PutObject':
                s = replace(s, held_type='', held_id='')
        s = replace(s, step_count=s.step_count + 1,
                    failure_count=s.failure_count + (0 if ok else 1))
        s = replace(s, episode_done=s.step_count >= 1000 or s.failure_count >= 10)
        self.s = s
        return StepOutcome(ok, 'ok' if ok else f'{action} failed', s)

    def plan(self, target: str, container: str, start: MapPose,
             blocked: tuple[tuple[int, int, int], ...] = ()) -> PlanOutcome:
        self.plan_calls.append((target, container, start))
        self.blocked_calls.append(tuple(blocked))
        return self.plans[min(len(self.plan_calls), len(self.plans)) - 1]

    def expert_navigation(self, subgoal_index: int, displacement_cells: int,
                          random_horizon: bool, seed: int) -> ExpertOutcome:
        self.expert_calls.append((subgoal_index, displacement_cells, random_horizon, seed))
        assert self.expert is not None
        if isinstance(self.expert, list):
            return self.expert[min(len(self.expert_calls), len(self.expert)) - 1]
        return self.expert


class FakeMasks(MaskSource):
    """Visible area per (type, horizon); records the queries."""

    def __init__(self, robot: FakeRobot, areas: dict[str, dict[int, int]]) -> None:
        super().__init__()
        self.robot, self.areas = robot, areas
        self.queries: list[tuple[str, str, int]] = []

    def mask(self, object_type: str, prefer_object_id: str = '',
             exclude_object_ids: Sequence[str] = ()) -> Detection | None:
        h = self.robot.state().horizon
        self.queries.append((object_type, prefer_object_id, h))
        area = self.areas.get(object_type, {}).get(h, 0)
        self.robot.masks_of['last'] = object_type
        if area == 0:
            self.last_message = f'no {object_type} visible'
            return None
        m = np.zeros((20, 20), dtype=bool)
        m.flat[:area] = True
        return Detection(object_type, m, 1.0, f'{object_type}|1')


WP = WaypointInfo(17, 18, 90, -1000, 'instance_mask', 'best sighting')
GOTO_APPLE = Subgoal(0, 'GotoLocation', 'Apple', 'CounterTop')
PICK_APPLE = Subgoal(1, 'PickupObject', 'Apple')


def phase(robot: FakeRobot, areas: dict[str, dict[int, int]], **config) -> ExecutionPhase:
    return ExecutionPhase(robot, FakeMasks(robot, areas), OracleInteractionPolicy(),
                          ExecutionConfig(**config))


def after_first(actions: list[str], name: str) -> list[str]:
    return actions[actions.index(name):]


def test_navigation_plan_search_then_interaction() -> None:
    robot = FakeRobot(plans=[PlanOutcome(True, 'ok', '', WP, ('MoveAhead', 'RotateRight'))])
    result = phase(robot, {'Apple': {45: 50, 30: 20, 60: 10}}).run([GOTO_APPLE, PICK_APPLE])
    # plan, the sweep from 30 (60 first: nearer end), back to h* = 45, then the pickup there
    assert robot.actions == (['MoveAhead', 'RotateRight', 'LookDown', 'LookDown']
                             + ['LookUp'] * 5 + ['LookDown'] * 4 + ['PickupObject'])
    assert robot.plan_calls == [('Apple', 'CounterTop', MapPose(18, 18, 0))]
    assert result.stop_reason == 'done' and result.subgoals_completed == 2
    assert result.waypoints == [replace(WP, horizon=45)]
    assert 'h* 45 by Apple' in result.log[0] and result.log[1].startswith('[1] PickupObject')
    assert 'done after 1 steps' in result.log[1]


def test_failed_interaction_backtracks_to_h_plus_15_then_h_minus_15() -> None:
    robot = FakeRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())],
                      interact=lambda a, t, h, r: h == 30)
    result = phase(robot, {'Apple': {45: 50, 60: 40, 30: 30}}).run([GOTO_APPLE, PICK_APPLE])
    assert after_first(robot.actions, 'PickupObject') == [
        'PickupObject',                       # at h* = 45: fails
        'LookDown', 'PickupObject',           # at 60: fails
        'LookUp', 'LookUp', 'PickupObject']   # at 30: succeeds
    assert result.subgoals_completed == 2 and robot.s.failure_count == 2


def test_interaction_fails_after_three_horizons_and_the_phase_goes_on() -> None:
    robot = FakeRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())],
                      interact=lambda a, t, h, r: a == 'ToggleObjectOn')
    toggle = Subgoal(2, 'ToggleObject', 'DeskLamp')
    result = phase(robot, {'Apple': {45: 50, 60: 40, 30: 30}, 'DeskLamp': {30: 9}}).run(
        [GOTO_APPLE, PICK_APPLE, toggle])
    assert robot.actions.count('PickupObject') == 3
    assert result.subgoals_completed == 2       # navigation and the toggle
    assert 'failed at PickupObject Apple' in result.log[1]
    assert result.log[2].endswith('succeeded at horizon 30')


def test_no_mask_counts_as_a_failed_try_without_a_step() -> None:
    robot = FakeRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())])
    goto_counter = Subgoal(0, 'GotoLocation', 'CounterTop')
    # h* = 45 by the counter; the apple shows only at 60 = h* + 15, the second try
    result = phase(robot, {'CounterTop': {45: 50, 30: 10}, 'Apple': {60: 5}}).run(
        [goto_counter, PICK_APPLE])
    assert after_first(robot.actions, 'LookDown')[-2:] == ['LookDown', 'PickupObject']
    assert robot.actions.count('PickupObject') == 1 and robot.s.failure_count == 0
    assert 'h 45: no Apple mask (no Apple visible)' in result.log[1]
    assert result.subgoals_completed == 2


def test_heat_decomposition_executes_with_the_held_instance_preferred() -> None:
    robot = FakeRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())],
                      s=RobotState(0.0, 0.0, 0, 30, held_type='Potato', held_id='Potato|7'))
    masks_areas = {'Microwave': {h: 100 for h in range(-30, 61, 15)},
                   'Potato': {h: 5 for h in range(-30, 61, 15)}}
    p = phase(robot, masks_areas)
    result = p.run([Subgoal(0, 'GotoLocation', 'Microwave'), Subgoal(1, 'HeatObject', 'Potato')])
    assert result.subgoals_completed == 2
    assert after_first(robot.actions, 'OpenObject') == [
        'OpenObject', 'PutObject', 'CloseObject', 'ToggleObjectOn', 'ToggleObjectOff',
        'OpenObject', 'PickupObject', 'CloseObject']
    pickups = [q for q in p.masks.queries if q[0] == 'Potato']
    assert pickups and pickups[-1][1] == 'Potato|7'


def test_stop_at_failure_limit() -> None:
    robot = FakeRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())],
                      interact=lambda *a: False)
    subgoals = [GOTO_APPLE] + [replace(PICK_APPLE, index=i) for i in range(1, 6)]
    result = phase(robot, {'Apple': {30: 9, 45: 9, 15: 9}}, max_failures=4).run(subgoals)
    assert result.stop_reason == 'failures'
    assert robot.s.failure_count == 4          # no step once the limit was reached
    assert 'stopped: 4 failures' in result.log[-1]
    assert len(result.log) < len(subgoals)


def test_stop_at_step_limit() -> None:
    robot = FakeRobot(plans=[PlanOutcome(True, 'ok', '', WP, ('RotateRight',) * 10)])
    result = phase(robot, {}, max_steps=5).run([GOTO_APPLE, PICK_APPLE])
    assert result.stop_reason == 'steps' and robot.s.step_count == 5
    assert result.subgoals_completed == 0 and len(result.log) == 1


def test_failed_move_replans_from_where_the_agent_is() -> None:
    first = PlanOutcome(True, 'ok', '', WP, ('MoveAhead', 'MoveAhead'))
    second = PlanOutcome(True, 'ok', '', WP, ('RotateRight', 'MoveAhead'))
    robot = FakeRobot(plans=[first, second], blocked={(0, 2)})
    result = phase(robot, {'Apple': {30: 9}}).run([GOTO_APPLE])
    assert robot.actions[:4] == ['MoveAhead', 'MoveAhead', 'RotateRight', 'MoveAhead']
    assert robot.plan_calls[1][2] == MapPose(17, 18, 0)   # re-planned after one cell ahead
    assert robot.blocked_calls == [(), ((17, 18, 0),)]    # around the move found blocked
    assert result.subgoals_completed == 1 and 're-planning' in result.log[0]
    assert len(result.waypoints) == 1


def test_plan_failure_is_logged_and_interactions_still_tried() -> None:
    robot = FakeRobot(plans=[PlanOutcome(False, 'Apple was never seen', 'NOT_OBSERVED')])
    result = phase(robot, {'Apple': {30: 9}}).run([GOTO_APPLE, PICK_APPLE])
    assert 'plan failed: NOT_OBSERVED: Apple was never seen' in result.log[0]
    assert robot.actions == ['PickupObject'] and result.subgoals_completed == 1
    assert result.waypoints == []


def test_expert_navigation_keeps_its_horizon_and_does_not_backtrack() -> None:
    expert = ExpertOutcome(True, 'ok', ('RotateLeft', 'MoveAhead', 'LookDown'),
                           goal_x=-0.25, goal_y=0.0, goal_rotation=270, goal_horizon=45)
    robot = FakeRobot(expert=expert, interact=lambda *a: False)
    result = phase(robot, {'Apple': {45: 9}}, navigation='expert', expert_displacement_cells=1,
                   expert_random_horizon=True, seed=7).run([replace(GOTO_APPLE, index=3),
                                                            PICK_APPLE])
    (call,) = robot.expert_calls
    assert call[:3] == (3, 1, True)
    again = FakeRobot(expert=expert, interact=lambda *a: False)
    phase(again, {'Apple': {45: 9}}, navigation='expert', expert_displacement_cells=1,
          expert_random_horizon=True, seed=7).run([replace(GOTO_APPLE, index=3), PICK_APPLE])
    assert again.expert_calls == [call]                  # the same seed gives the same draw
    assert robot.actions == ['RotateLeft', 'MoveAhead', 'LookDown', 'PickupObject']
    assert robot.plan_calls == []
    wp = result.waypoints[0]
    assert (wp.row, wp.col, wp.rotation, wp.horizon, wp.source) == (18, 17, 270, 45, 'expert')
    assert 'ORACLE expert navigation' in result.log[0]
    assert result.subgoals_completed == 1


@pytest.mark.parametrize('seed', [0, 1, 5])
def test_random_horizon_no_search_no_backtracking(seed: int) -> None:
    expected = random_horizon(np.random.default_rng(seed))
    runs = []
    for _ in range(2):
        robot = FakeRobot(plans=[PlanOutcome(True, 'ok', '', WP, ('MoveAhead',))],
                          interact=lambda *a: False)
        everywhere = {h: 9 for h in range(-30, 61, 15)}
        result = phase(robot, {'Apple': everywhere}, horizon_strategy='random',
                       seed=seed).run([GOTO_APPLE, PICK_APPLE])
        looks = robot.actions[1:-1]
        n = (expected - 30) // 15
        assert looks == (['LookDown'] * n if n >= 0 else ['LookUp'] * -n)
        assert robot.actions[-1] == 'PickupObject' and robot.actions.count('PickupObject') == 1
        assert result.waypoints[0].horizon == expected
        runs.append(robot.actions)
    assert runs[0] == runs[1]


def test_config_rejects_unknown_switches() -> None:
    with pytest.raises(ValueError, match='navigation'):
        ExecutionConfig(navigation='teleport')
    with pytest.raises(ValueError, match='horizon_strategy'):
        ExecutionConfig(horizon_strategy='sweep')
    with pytest.raises(ValueError):
        ExecutionConfig(expert_displacement_cells=-1)


def test_robot_error_ends_the_phase_with_the_log_so_far() -> None:
    def broken_plan(target: str, container: str, start: MapPose,
                    blocked: tuple[tuple[int, int, int], ...] = ()) -> PlanOutcome:
        raise RobotError('/amslam/plan_to_object did not answer within 10.0 s')

    robot = FakeRobot(interact=lambda *a: True)
    robot.plan = broken_plan  # type: ignore[method-assign]
    result = phase(robot, {'Apple': {30: 9}}).run([PICK_APPLE, GOTO_APPLE, PICK_APPLE])
    assert result.stop_reason == 'error' and result.subgoals_completed == 1
    assert len(result.log) == 2 and 'error: /amslam/plan_to_object did not answer' in (
        result.log[1])


class PositionMasks(MaskSource):
    """Masks by object type that show only while ``visible(type, robot)`` holds."""

    def __init__(self, robot: FakeRobot, visible: Callable[[str, FakeRobot], bool]) -> None:
        super().__init__()
        self.robot, self.visible = robot, visible
        self.queries: list[tuple[str, str]] = []

    def mask(self, object_type: str, prefer_object_id: str = '',
             exclude_object_ids: Sequence[str] = ()) -> Detection | None:
        self.queries.append((object_type, prefer_object_id))
        if not self.visible(object_type, self.robot):
            self.last_message = f'no {object_type} visible'
            return None
        m = np.zeros((20, 20), dtype=bool)
        m[:4] = True
        return Detection(object_type, m, 1.0, prefer_object_id or f'{object_type}|1')


def _take_the_bowl_from_the_cabinet(robot: FakeRobot) -> tuple[PositionMasks, ExecutionResult]:
    """Go to a cabinet and take a bowl that is visible only from x > 0.1 (after one MoveAhead);
    checks the actions every expert re-navigation variant ends with."""
    masks = PositionMasks(robot, lambda t, r: t == 'Cabinet' or r.s.x > 0.1)
    goto = Subgoal(0, 'GotoLocation', 'Bowl', 'Cabinet', object_ids=('Cabinet|4',))
    pick = Subgoal(1, 'PickupObject', 'Bowl', 'Cabinet', object_ids=('Bowl|2',))
    result = ExecutionPhase(robot, masks, OracleInteractionPolicy(),
                            ExecutionConfig(navigation='expert')).run([goto, pick])
    assert robot.actions == ['RotateRight', 'OpenObject', 'MoveAhead', 'PickupObject',
                             'CloseObject']
    return masks, result


def test_expert_navigation_again_between_the_actions_of_a_subgoal() -> None:
    """The cabinet the expert opened hides the bowl from the pose it chose: after the Open,
    the expert's navigation from there leads to where the bowl can be taken."""
    routes = [ExpertOutcome(True, 'ok', ('RotateRight',), 0.0, 0.0, 90, 30),
              ExpertOutcome(True, 'ok', ('MoveAhead',), 0.25, 0.0, 90, 30)]
    robot = FakeRobot(expert=routes)
    masks, result = _take_the_bowl_from_the_cabinet(robot)
    assert [c[:3] for c in robot.expert_calls] == [(0, 0, False), (0, 0, False)]
    assert ('Bowl', 'Bowl|2') in masks.queries and ('Cabinet', 'Cabinet|4') in masks.queries
    assert result.subgoals_completed == 2 and 'ORACLE expert re-navigation' in result.log[1]


def test_no_expert_navigation_again_for_a_first_action_or_with_the_planner() -> None:
    route = ExpertOutcome(True, 'ok', ('MoveAhead',), 0.25, 0.0, 0, 30)
    robot = FakeRobot(expert=route)
    masks = PositionMasks(robot, lambda t, r: False)
    pick = Subgoal(1, 'PickupObject', 'Bowl', object_ids=('Bowl|2',))
    ExecutionPhase(robot, masks, OracleInteractionPolicy(),
                   ExecutionConfig(navigation='expert')).run([GOTO_APPLE, pick])
    assert len(robot.expert_calls) == 1      # the first action's pose is the expert's
    planner = FakeRobot(plans=[PlanOutcome(True, 'ok', '', WP, ())])
    hidden = PositionMasks(planner, lambda t, r: t == 'Cabinet')
    goto = Subgoal(0, 'GotoLocation', 'Bowl', 'Cabinet', object_ids=('Cabinet|4',))
    result = ExecutionPhase(planner, hidden, OracleInteractionPolicy(), ExecutionConfig()).run(
        [goto, replace(pick, container='Cabinet')])
    assert planner.expert_calls == [] and result.subgoals_completed == 1


def test_only_the_first_interaction_after_a_navigation_opens_what_it_went_for() -> None:
    """Goto (for the Microwave the apple is in), Slice the apple, Put the knife on the counter
    right there: the Put must not open the microwave again."""
    route = ExpertOutcome(True, 'ok', (), 0.0, 0.0, 0, 30)
    robot = FakeRobot(expert=route, s=RobotState(0.0, 0.0, 0, 30, held_type='Knife',
                                                   held_id='Knife|3'))
    masks = PositionMasks(robot, lambda t, r: True)
    goto = Subgoal(0, 'GotoLocation', 'Apple', 'Microwave', object_ids=('Microwave|1',))
    cut = Subgoal(1, 'SliceObject', 'Apple', 'Microwave', object_ids=('Apple|2', 'Knife|3'))
    put = Subgoal(2, 'PutObject', 'Knife', receptacle='CounterTop',
                  object_ids=('Knife|3', 'CounterTop|4'))
    result = ExecutionPhase(robot, masks, OracleInteractionPolicy(),
                            ExecutionConfig(navigation='expert')).run([goto, cut, put])
    assert robot.actions == ['OpenObject', 'SliceObject', 'CloseObject', 'PutObject']
    assert result.subgoals_completed == 3


def test_empty_hands_try_no_put_and_no_slice() -> None:
    """A pickup that failed leaves the hands empty: the Put and the Slice after it are not
    tried (each try would be a failed action of the episode's 10); with the switch off they
    are, and fail."""
    route = ExpertOutcome(True, 'ok', (), 0.0, 0.0, 0, 30)
    pick = Subgoal(1, 'PickupObject', 'Apple', object_ids=('Apple|2',))
    put = Subgoal(2, 'PutObject', 'Apple', receptacle='CounterTop',
                  object_ids=('Apple|2', 'CounterTop|4'))
    cut = Subgoal(3, 'SliceObject', 'Bread', object_ids=('Bread|5', 'Knife|3'))
    for skip in (True, False):
        robot = FakeRobot(expert=route, interact=lambda a, k, h, r: a != 'PickupObject' and (
            a not in ('PutObject', 'SliceObject') or bool(r.s.held_id)))   # as the simulator
        masks = PositionMasks(robot, lambda t, r: True)
        result = ExecutionPhase(robot, masks, OracleInteractionPolicy(), ExecutionConfig(
            navigation='expert', skip_empty_handed=skip)).run([GOTO_APPLE, pick, put, cut])
        tried = [a for a in robot.actions if a in ('PutObject', 'SliceObject')]
        assert result.subgoals_completed == 1
        if skip:
            assert tried == [] and robot.s.failure_count == 1      # the pickup's
            assert any('not tried: holding nothing' in line for line in result.log)
        else:
            assert tried == ['PutObject', 'SliceObject'] and robot.s.failure_count == 3
    held = FakeRobot(expert=route)
    masks = PositionMasks(held, lambda t, r: True)
    result = ExecutionPhase(held, masks, OracleInteractionPolicy(), ExecutionConfig(
        navigation='expert')).run([GOTO_APPLE, pick, put])
    assert result.subgoals_completed == 3 and held.actions[-1] == 'PutObject'


def test_random_draws_differ_between_subgoals_and_episodes() -> None:
    """The expert's perturbation seeds mix the seed, the episode and the subgoal: consecutive
    small seeds would give numpy's first draws alike (the same random horizon everywhere)."""
    route = ExpertOutcome(True, 'ok', (), 0.0, 0.0, 0, 30)

    def seeds(episode: tuple[int, ...]) -> list[int]:
        robot = FakeRobot(expert=route)
        subgoals = [replace(GOTO_APPLE, index=i) for i in (0, 2, 4)]
        phase(robot, {}, navigation='expert', expert_random_horizon=True).run(subgoals, episode)
        return [c[3] for c in robot.expert_calls]

    first, other = seeds((0, 0)), seeds((1, 0))
    assert len(set(first)) == 3 and not set(first) & set(other)
    assert seeds((0, 0)) == first
    assert len({int(np.random.default_rng(s).choice(7)) for s in first + other}) > 1


def test_taking_an_object_again_asks_for_the_route_of_its_pickup_subgoal() -> None:
    """Heat: after the microwave's toggles the apple is taken out again; the expert's route
    for that is the one of the navigation before the apple's PickupObject subgoal (0), not of
    the one before the HeatObject (2)."""
    routes = [ExpertOutcome(True, 'ok', (), 0.0, 0.0, 0, 30),          # Goto 0
              ExpertOutcome(True, 'ok', (), 0.0, 0.0, 0, 30),          # Goto 2
              ExpertOutcome(True, 'ok', ('MoveAhead',), 0.0, 0.25, 0, 30)]  # again, for 0
    robot = FakeRobot(expert=routes, s=RobotState(0.0, 0.0, 0, 30))
    taken = {'n': 0}

    def visible(t: str, r: FakeRobot) -> bool:
        return t != 'Apple' or r.s.y > 0.1 or taken['n'] == 0

    def interact(action: str, t: str, h: int, r: FakeRobot) -> bool:
        taken['n'] += action == 'PickupObject'
        return True

    robot.interact = interact
    masks = PositionMasks(robot, visible)
    subgoals = [Subgoal(0, 'GotoLocation', 'Apple', object_ids=('Apple|1',)),
                Subgoal(1, 'PickupObject', 'Apple', object_ids=('Apple|1',)),
                Subgoal(2, 'GotoLocation', 'Microwave', object_ids=('Microwave|2',)),
                Subgoal(3, 'HeatObject', 'Apple', receptacle='Microwave',
                        object_ids=('Apple|1', 'Microwave|2'))]
    result = ExecutionPhase(robot, masks, OracleInteractionPolicy(),
                            ExecutionConfig(navigation='expert')).run(subgoals)
    assert [c[0] for c in robot.expert_calls] == [0, 2, 0]
    assert result.subgoals_completed == 4, result.log
    assert 'ORACLE expert re-navigation (subgoal 0)' in result.log[3]


class ActionRouteRobot(FakeRobot):
    """A robot whose expert also routes to a given interaction (the sim_node service)."""

    def __init__(self, action_route: ExpertOutcome, **kwargs: object) -> None:
        super().__init__(**kwargs)
        self.action_route = action_route
        self.action_calls: list[tuple[str, str, str]] = []

    def expert_route_to_action(self, action: str, object_id: str,
                               object_type: str) -> ExpertOutcome:
        self.action_calls.append((action, object_id, object_type))
        return self.action_route


def test_expert_route_to_the_failed_action_is_preferred() -> None:
    """A later action that fails where the agent stands asks the expert for the pose of that
    very action (instance and type), and goes on from there."""
    first = ExpertOutcome(True, 'ok', ('RotateRight',), 0.0, 0.0, 90, 30)
    robot = ActionRouteRobot(ExpertOutcome(True, 'ok', ('MoveAhead',), 0.25, 0.0, 90, 30),
                             expert=[first])
    _, result = _take_the_bowl_from_the_cabinet(robot)
    assert robot.action_calls == [('PickupObject', 'Bowl|2', 'Bowl')]
    assert [c[:3] for c in robot.expert_calls] == [(0, 0, False)]
    assert 'ORACLE expert route to PickupObject Bowl|2' in result.log[1]


class ObservedRobot(FakeRobot):
    """Plans succeed only for the target types the map has a sign of."""

    def __init__(self, observed: set[str], **kwargs: object) -> None:
        super().__init__(**kwargs)
        self.observed = observed

    def plan(self, target: str, container: str, start: MapPose,
             blocked: tuple[tuple[int, int, int], ...] = ()) -> PlanOutcome:
        self.plan_calls.append((target, container, start))
        if target in self.observed or container in self.observed:
            return PlanOutcome(True, 'ok', '', WP, ('MoveAhead',))
        return PlanOutcome(False, f'no sign of {target}', 'NOT_OBSERVED')


GOTO_TV_STAND = Subgoal(0, 'GotoLocation', 'Bowl', 'Dresser', source='parser',
                        alternatives=(('Vase', 'Shelf'), ('Bowl', 'TVStand')))
PICK_ANY = Subgoal(1, 'PickupObject', source='parser')


def test_a_reading_the_map_has_no_sign_of_falls_back_on_the_next_observed_one() -> None:
    robot = ObservedRobot({'TVStand'})
    result = phase(robot, {'Bowl': {30: 40}}).run([GOTO_TV_STAND, PICK_ANY])
    # one plan per reading tried; the observed reading's plan is the one executed
    assert [c[:2] for c in robot.plan_calls] == [
        ('Bowl', 'Dresser'), ('Vase', 'Shelf'), ('Bowl', 'TVStand')]
    assert "the parser's reading Bowl (in TVStand) instead" in result.log[0]
    assert result.subgoals_completed == 2  # the pickup acts on the reading navigated to
    assert robot.actions[0] == 'MoveAhead' and robot.actions[-1] == 'PickupObject'


def test_no_fallback_when_the_first_reading_is_observed_or_the_switch_is_off() -> None:
    robot = ObservedRobot({'Dresser', 'TVStand'})
    phase(robot, {'Bowl': {30: 40}}).run([GOTO_TV_STAND])
    assert [c[:2] for c in robot.plan_calls] == [('Bowl', 'Dresser')]
    robot = ObservedRobot({'TVStand'})
    result = phase(robot, {}, use_parser_alternatives=False).run([GOTO_TV_STAND])
    assert [c[:2] for c in robot.plan_calls] == [('Bowl', 'Dresser')]
    assert 'NOT_OBSERVED' in result.log[0] and result.subgoals_completed == 0
    robot = ObservedRobot(set())
    result = phase(robot, {}).run([GOTO_TV_STAND])
    assert "nor of the parser's 2 other readings" in result.log[0]
    assert len(robot.plan_calls) == 3  # the first reading and the two alternatives
