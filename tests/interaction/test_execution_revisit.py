"""The execution phase chooses among a subgoal's readings by what the agent perceives, and keeps
one name for one object (fake robot, no ROS)."""

from __future__ import annotations

from amslam_interaction.execution import ExpertOutcome, PlanOutcome
from amslam_interaction.subgoal_source import Subgoal
from tests.interaction.test_execution import WP, FakeRobot, phase

EXPERT = ExpertOutcome(True, 'ok', ('MoveAhead',), 0.0, 0.25, 0, 30)
KNIFE_READINGS = (('ButterKnife', 'CounterTop'), ('Knife', 'DiningTable'))


def knife_task(source: str = 'task') -> list[Subgoal]:
    """Go to the knife, pick it up, go to the drawer, put it there; the reader named the knife in
    each subgoal (as the task source does)."""
    return [Subgoal(0, 'GotoLocation', 'Knife', 'CounterTop', source=source,
                    alternatives=KNIFE_READINGS),
            Subgoal(1, 'PickupObject', 'Knife', 'CounterTop', source=source),
            Subgoal(2, 'GotoLocation', 'Drawer', source=source),
            Subgoal(3, 'PutObject', 'Knife', '', 'Drawer', source=source)]


def test_a_failed_pickup_takes_the_reading_in_view() -> None:
    robot = FakeRobot(expert=EXPERT)
    areas = {'ButterKnife': {30: 40}, 'Drawer': {30: 50}}
    result = phase(robot, areas, navigation='expert').run(knife_task())
    assert result.subgoals_completed == 4, result.log
    assert 'revisited the reading: ButterKnife in view' in result.log[1]
    assert result.log[1].startswith('[1] PickupObject Knife')
    # the put names the chosen type: the held object is a ButterKnife from now on
    assert '[3] PutObject ButterKnife -> Drawer' in result.log[3]
    assert robot.s.failure_count == 0  # no mask of a Knife, so no failed action was sent


def test_no_revisit_when_switched_off_or_nothing_in_view() -> None:
    robot = FakeRobot(expert=EXPERT)
    off = phase(robot, {'ButterKnife': {30: 40}}, navigation='expert',
                revisit_readings=False).run(knife_task())
    assert 'revisited' not in off.log[1] and 'failed' in off.log[1]
    robot = FakeRobot(expert=EXPERT)
    none = phase(robot, {}, navigation='expert').run(knife_task())
    assert 'none of the 2 other readings in view' in none.log[1]


def test_a_revisit_changes_the_container_of_an_openable() -> None:
    robot = FakeRobot(expert=EXPERT)
    sgs = [Subgoal(0, 'GotoLocation', 'Apple', 'CounterTop', source='task',
                   alternatives=(('Apple', 'Fridge'),)),
           Subgoal(1, 'PickupObject', 'Apple', 'CounterTop', source='task')]
    # the apple is in the closed fridge: no apple in view, but the fridge is
    result = phase(robot, {'Fridge': {30: 60}}, navigation='expert').run(sgs)
    assert 'revisited the reading: Fridge in view' in result.log[1]
    assert 'OpenObject' in robot.actions


def test_parser_subgoals_without_names_follow_the_navigation() -> None:
    robot = FakeRobot(expert=EXPERT)
    sgs = [Subgoal(0, 'GotoLocation', 'Knife', 'CounterTop', source='parser',
                   alternatives=KNIFE_READINGS),
           Subgoal(1, 'PickupObject', source='parser')]
    result = phase(robot, {'ButterKnife': {30: 40}}, navigation='expert').run(sgs)
    assert result.subgoals_completed == 2 and 'PickupObject ButterKnife' in result.log[1]


def test_a_reading_chosen_by_the_map_renames_the_later_subgoals() -> None:
    plans = [PlanOutcome(False, 'no sign', 'NOT_OBSERVED'),
             PlanOutcome(True, 'ok', '', WP, ('MoveAhead',))]
    robot = FakeRobot(plans=plans)
    areas = {'ButterKnife': {h: 40 for h in range(-30, 61, 15)},
             'Drawer': {h: 50 for h in range(-30, 61, 15)}}
    result = phase(robot, areas).run(knife_task())
    assert "the task's reading ButterKnife" in result.log[0]
    assert '[1] PickupObject ButterKnife' in result.log[1]
    assert '[3] PutObject ButterKnife -> Drawer' in result.log[3]


def test_with_the_planner_a_reading_out_of_view_is_navigated_to() -> None:
    plans = [PlanOutcome(True, 'ok', '', WP, ('MoveAhead',))]
    robot = FakeRobot(plans=plans)

    class Sight(dict):
        """ButterKnife in view only after the second MoveAhead (the second navigation)."""

        def get(self, key, default=None):
            if key == 'ButterKnife':
                moved = robot.actions.count('MoveAhead') >= 2
                return {h: 40 for h in range(-30, 61, 15)} if moved else {}
            return super().get(key, default)

    result = phase(robot, Sight()).run(knife_task()[:2])
    assert 'revisited the reading: to ButterKnife (in CounterTop) on the map' in result.log[1]
    assert result.subgoals_completed == 2, result.log
    assert [c[0] for c in robot.plan_calls] == ['Knife', 'ButterKnife']


def test_a_first_action_refused_revisits_the_reading() -> None:
    # a Knife is in view but its pickup fails (too far, say): nothing in the world changed, so
    # the next reading in view is taken
    robot = FakeRobot(expert=EXPERT, interact=lambda action, kind, h, r: kind != 'Knife')
    result = phase(robot, {'Knife': {30: 40}, 'ButterKnife': {30: 40}},
                   navigation='expert').run(knife_task()[:2])
    assert 'PickupObject Knife failed' in result.log[1]
    assert 'revisited the reading: ButterKnife in view' in result.log[1]
    assert result.subgoals_completed == 2 and robot.s.failure_count == 1


def test_no_revisit_after_the_first_action_succeeded() -> None:
    # the fridge opened, the apple was not taken: the world changed, the reading stays
    robot = FakeRobot(expert=EXPERT, interact=lambda action, kind, h, r: action != 'PickupObject')
    sgs = [Subgoal(0, 'GotoLocation', 'Apple', 'Fridge', source='task',
                   alternatives=(('Tomato', 'Fridge'),)),
           Subgoal(1, 'PickupObject', 'Apple', 'Fridge', source='task')]
    result = phase(robot, {'Fridge': {30: 60}, 'Apple': {30: 20}, 'Tomato': {30: 20}},
                   navigation='expert').run(sgs)
    assert 'OpenObject' in robot.actions and 'revisited' not in result.log[1]
    assert 'failed at PickupObject Apple' in result.log[1]
