"""Exploration driver, stop conditions, coverage, and the random-exploration ablation policy."""

import numpy as np
import pytest

from amslam_common.map_frame import START_POSE, step_pose
from amslam_common.vocabulary import NAVIGABLE_CHANNEL
from amslam_exploration.augmentation import action_names, augment
from amslam_exploration.budget import ExplorationBudget
from amslam_exploration.coverage import CoverageTracker, coverage, coverage_efficiency
from amslam_exploration.driver import ExplorationDriver
from amslam_exploration.policy import (
    ExplorationObservation,
    ExplorationPolicy,
    ExplorationSubgoal,
    ExplorationTask,
)
from amslam_exploration.random_exploration import RandomExplorationPolicy, navigable_boundary
from amslam_mapping.explored_area import ExploredArea
from amslam_mapping.neural_slam import SemanticMap
from amslam_mapping.spatial_transformer import egocentric_integer


class GridWorld:
    """A tiny ground-truth world: MoveAhead succeeds into free cells; the map sees a GT patch."""

    def __init__(self, free):
        self.free = free
        self.pose = START_POSE
        self.horizon = 30
        self.map = SemanticMap()
        self.explored = ExploredArea()
        self._observe()

    def _observe(self):
        gt = np.zeros((21, 37, 37), dtype=np.float32)
        gt[NAVIGABLE_CHANNEL] = self.free
        self.map.update(self.pose, egocentric_integer(gt, self.pose, 10, 7))
        self.explored.update(self.pose)

    def execute(self, action):
        ok = True
        if action == 'MoveAhead':
            nxt = step_pose(self.pose, action)
            ok = bool(0 <= nxt.row < 37 and 0 <= nxt.col < 37 and self.free[nxt.row, nxt.col])
            if ok:
                self.pose = nxt
        elif action in ('RotateLeft', 'RotateRight'):
            self.pose = step_pose(self.pose, action)
        elif action == 'LookUp':
            ok = self.horizon > -30
            self.horizon -= 15 * ok
        elif action == 'LookDown':
            ok = self.horizon < 60
            self.horizon += 15 * ok
        self._observe()
        return ok

    def observation(self, navigable=None):
        return ExplorationObservation(
            self.pose, self.horizon, self.explored.egocentric(),
            self.map.navigable() if navigable is None else navigable)


def run(driver, world, task=None, navigable=None, limit=2000):
    driver.reset(ExplorationTask() if task is None else task, world.pose)
    executed = []
    for _ in range(limit):
        a = driver.next_action(world.observation(navigable))
        if a is None:
            break
        executed.append(a)
        driver.report(world.execute(a.action), world.pose)
    return executed


def room():
    free = np.zeros((37, 37), dtype=bool)
    free[6:31, 6:31] = True
    free[12:16, 10:26] = False  # a table-like block
    return free


class Scripted(ExplorationPolicy):
    def __init__(self, script):
        self.script = script
        self.subgoals = []

    def reset(self, task):
        self.i = 0

    def start_subgoal(self, index):
        self.subgoals.append(index)

    def act(self, observation):
        a = self.script[self.i % len(self.script)]
        self.i += 1
        return a


def test_driver_executes_the_augmented_stream_and_stops_after_last_subgoal():
    script = ['MoveAhead', 'RotateRight', 'MoveAhead', 'Stop', 'MoveAhead', 'RotateLeft', 'Stop']
    policy = Scripted(script)
    world = GridWorld(room())
    task = ExplorationTask('goal', (ExplorationSubgoal('go to the sofa', 'pick up'),
                                    ExplorationSubgoal('go to the table')))
    driver = ExplorationDriver(policy)
    executed = run(driver, world, task)
    assert executed == augment([a for a in script if a != 'Stop'])
    assert driver.stop_reason == 'stop' and policy.subgoals == [0, 1]
    assert action_names(driver.history).count('Stop') == 2
    assert driver.coverage.policy_steps == 5
    assert driver.coverage.total_steps == len(executed) == driver.budget.steps


def test_budget_stops_at_500_steps_including_injected():
    driver = ExplorationDriver(Scripted(['RotateRight', 'RotateLeft']))
    executed = run(driver, GridWorld(room()))
    assert len(executed) == 500 and driver.stop_reason == 'steps'
    assert sum(not a.injected for a in executed) < 200  # most steps are the zigzag


def test_budget_stops_at_4_failures():
    walled = np.zeros((37, 37), dtype=bool)
    walled[18, 18] = True  # the agent cannot move anywhere
    driver = ExplorationDriver(Scripted(['MoveAhead']))
    executed = run(driver, GridWorld(walled))
    assert driver.stop_reason == 'failures' and driver.budget.failures == 4
    assert action_names(executed).count('MoveAhead') == 4


def test_budget_counts():
    b = ExplorationBudget(max_steps=3, max_failures=2)
    b.record(True)
    b.record(False)
    assert not b.exhausted and b.steps_left == 1
    b.record(False)
    assert b.stop_reason == 'failures'
    b.reset()
    b.record_stop()
    assert b.stop_reason == 'stop'


def test_coverage_helpers():
    assert coverage([(1, 2, 0), (1, 2, 90), (2, 2, 0)]) == 2
    assert coverage_efficiency(3, 4) == 0.75 and coverage_efficiency(0, 0) == 0.0
    t = CoverageTracker()
    t.visit((18, 18, 0))
    for injected, pose in [(False, (17, 18, 0)), (True, (17, 18, 0)), (False, (17, 18, 90))]:
        t.record_step(injected)
        t.visit(pose)
    assert (t.coverage, t.policy_steps, t.total_steps, t.efficiency) == (2, 2, 3, 1.0)


def test_navigable_boundary():
    nav = np.zeros((6, 6), dtype=bool)
    nav[1:5, 1:5] = True
    b = navigable_boundary(nav)
    assert b.sum() == 12 and not b[2:4, 2:4].any()
    assert navigable_boundary(np.ones((3, 3), dtype=bool)).sum() == 8


def test_random_exploration_runs_in_a_room():
    world = GridWorld(room())
    policy = RandomExplorationPolicy(seed=3)
    driver = ExplorationDriver(policy)
    executed = run(driver, world)
    # Starts with the zigzag start, then 4 RotateRight each followed by a look pair.
    assert action_names(executed[:3]) == ['LookDown', 'LookUp', 'LookUp']
    assert [a.action for a in executed[3:15:3]] == ['RotateRight'] * 4
    assert all(not a.injected for a in executed[3:15:3])
    assert driver.stop_reason == 'steps' and len(executed) == 500
    assert driver.budget.failures == 0  # it plans over the observed navigable area only
    assert policy.n_targets >= 2
    assert driver.coverage.coverage >= 30
    assert 0.3 < driver.coverage.efficiency <= 1.01
    spins = [a for a in executed if a.kind == 'spin']
    moves = [a for a in executed if a.action == 'MoveAhead']
    # 4 per 2 moves (the 500-step budget may cut the last spin short).
    assert 4 * (len(moves) // 2) - 3 <= len(spins) <= 4 * (len(moves) // 2)
    # Seeded: the same seed repeats the run, another seed differs.
    again = run(ExplorationDriver(RandomExplorationPolicy(seed=3)), GridWorld(room()))
    other = run(ExplorationDriver(RandomExplorationPolicy(seed=4)), GridWorld(room()))
    assert again == executed and other != executed


def test_random_exploration_recovers_from_a_wrong_map():
    # The map claims a wall-free room, but a real wall stops the agent: failed moves are
    # remembered and the run ends by the failure budget rather than looping forever.
    truth = room()
    truth[17, :] = False
    truth[17, 18] = True
    truth[16, 18] = False  # directly ahead of the start, hidden from the "map"
    lying_map = np.zeros((37, 37), dtype=bool)
    lying_map[6:31, 6:31] = True
    world = GridWorld(truth)
    policy = RandomExplorationPolicy(seed=0)
    driver = ExplorationDriver(policy)
    executed = run(driver, world, navigable=lying_map)
    assert driver.stop_reason in ('failures', 'steps')
    assert 1 <= driver.budget.failures <= 4
    assert len(policy.blocked) >= 1  # the failed transitions are not retried
    assert len(executed) <= 500


def test_random_policy_needs_navigable_and_never_stops_by_itself():
    """Nothing reachable on the map (a small room, post-processed away): random actions, so
    that the map can grow; exploration ends by the budget or the failures (paper, Ablation I)."""
    p = RandomExplorationPolicy(initial_rotations=0)
    p.reset(ExplorationTask())
    with pytest.raises(ValueError):
        p.act(ExplorationObservation(START_POSE, 30))
    nav = np.zeros((37, 37), dtype=bool)
    actions = [p.act(ExplorationObservation(START_POSE, 30, navigable=nav)) for _ in range(60)]
    assert 'Stop' not in actions
    assert set(actions) == {'MoveAhead', 'RotateLeft', 'RotateRight'}
    again = RandomExplorationPolicy(initial_rotations=0)
    assert [again.act(ExplorationObservation(START_POSE, 30, navigable=nav))
            for _ in range(60)] == actions                      # seeded


def test_random_exploration_of_a_closet_ends_by_the_budget():
    truth = np.zeros((37, 37), dtype=bool)
    truth[17:20, 18] = True                                     # a 1-cell-wide closet
    driver = ExplorationDriver(RandomExplorationPolicy(seed=3))
    run(driver, GridWorld(truth), navigable=np.zeros((37, 37), dtype=bool))
    assert driver.stop_reason in ('failures', 'steps')
