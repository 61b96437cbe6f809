"""The exploration phase core against a fake world: lock-step, stop conditions, coverage."""

from __future__ import annotations

import numpy as np
import pytest

from amslam_common.map_frame import GRID_SIZE, MapPose
from amslam_exploration.budget import ExplorationBudget
from amslam_exploration.driver import ExplorationDriver
from amslam_exploration.phase import (
    STOP_ERROR,
    STOP_REASONS,
    AgentView,
    ExplorationPhase,
    ExplorationWorld,
    ExplorationWorldError,
    StepMaps,
)
from amslam_exploration.policy import POLICIES, ExplorationObservation, ExplorationPolicy
from amslam_exploration.policy import ExplorationTask as Task

MOVES = {0: (-1, 0), 90: (0, 1), 180: (1, 0), 270: (0, -1)}


class GridWorld(ExplorationWorld):
    """An open room: MoveAhead moves one cell unless it leaves the room; turns turn."""

    def __init__(self, done_after: int | None = None) -> None:
        self.agent = AgentView(MapPose(18, 18, 0), 30, 0)
        self.log: list[tuple[str, bool]] = []
        self.maps_asked: list[int] = []
        self.stopped = False
        self.done_after = done_after

    def start(self) -> AgentView:
        return self.agent

    def maps(self, agent: AgentView) -> StepMaps:
        self.maps_asked.append(agent.step_count)
        nav = np.zeros((GRID_SIZE, GRID_SIZE), bool)
        nav[15:22, 15:22] = True
        return StepMaps(nav, np.zeros((GRID_SIZE, GRID_SIZE), np.float32))

    def execute(self, action: str, injected: bool) -> AgentView:
        self.log.append((action, injected))
        a = self.agent
        row, col, rot, ok = a.pose.row, a.pose.col, a.pose.rot, True
        if action == 'MoveAhead':
            dr, dc = MOVES[rot]
            ok = 15 <= row + dr < 22 and 15 <= col + dc < 22
            row, col = (row + dr, col + dc) if ok else (row, col)
        elif action in ('RotateLeft', 'RotateRight'):
            rot = (rot + (90 if action == 'RotateRight' else -90)) % 360
        horizon = a.horizon_deg + {'LookUp': -15, 'LookDown': 15}.get(action, 0)
        step = a.step_count + 1
        done = self.done_after is not None and step >= self.done_after
        self.agent = AgentView(MapPose(row, col, rot), horizon, step, done, action, ok)
        return self.agent

    def announce_stop(self) -> None:
        self.stopped = True


class Scripted(ExplorationPolicy):
    def __init__(self, actions: list[str]) -> None:
        self.actions = actions
        self.seen: list[ExplorationObservation] = []

    def reset(self, task: Task) -> None:
        self.left = list(self.actions)

    def act(self, observation: ExplorationObservation) -> str:
        self.seen.append(observation)
        return self.left.pop(0) if self.left else 'Stop'


def run(policy: ExplorationPolicy, world: GridWorld, steps: int = 500, failures: int = 4) -> object:
    driver = ExplorationDriver(policy, budget=ExplorationBudget(steps, failures))
    return ExplorationPhase(driver, world).run(Task(goal='find the apple'))


def test_a_policy_stop_ends_the_phase_and_is_announced() -> None:
    world, policy = GridWorld(), Scripted(['MoveAhead', 'MoveAhead'])
    result = run(policy, world)
    assert result.stop_reason == 'stop' and world.stopped  # type: ignore[attr-defined]
    policy_moves = [a for a, injected in world.log if not injected]
    assert policy_moves == ['MoveAhead', 'MoveAhead']
    assert result.policy_steps == 2 and result.steps == len(world.log)  # type: ignore[attr-defined]
    # every decision saw the maps of the step it was made at
    assert world.maps_asked == sorted(world.maps_asked) and world.maps_asked[-1] == len(world.log)
    assert policy.seen[-1].last_action == world.log[-1][0]


def test_failures_and_the_step_budget_stop_the_phase() -> None:
    into_the_wall = run(Scripted(['MoveAhead'] * 20), GridWorld(), failures=2)
    assert into_the_wall.stop_reason == 'failures' and into_the_wall.failures == 2  # type: ignore[attr-defined]
    budget = run(Scripted(['RotateLeft'] * 50), GridWorld(), steps=7)
    assert budget.stop_reason == 'budget' and budget.steps == 7  # type: ignore[attr-defined]


def test_the_episode_ending_ends_the_phase_and_an_over_episode_is_an_error() -> None:
    result = run(Scripted(['RotateLeft'] * 50), GridWorld(done_after=3))
    assert result.episode_done and result.steps == 3  # type: ignore[attr-defined]
    world = GridWorld()
    world.agent = AgentView(MapPose(18, 18, 0), 30, 5, episode_done=True)
    with pytest.raises(ExplorationWorldError, match='already over'):
        run(Scripted([]), world)


def test_the_registered_policies_and_the_reasons_of_the_service() -> None:
    from amslam_msgs.srv import Explore

    assert {'none', 'random'} <= set(POLICIES.names())
    assert not POLICIES.create('none', None).explores
    seeded = POLICIES.create('random', type('P', (), {'seed': 3})())
    assert seeded.explores and seeded.seed == 3  # type: ignore[attr-defined]
    codes = Explore.Response
    assert set(STOP_REASONS.values()) == {codes.STOP_POLICY, codes.STOP_FAILURES,
                                          codes.STOP_BUDGET}
    assert codes.STOP_ERROR == STOP_ERROR


def test_the_random_policy_runs_to_its_budget_deterministically() -> None:
    first, second = GridWorld(), GridWorld()
    for world in (first, second):
        run(POLICIES.create('random', type('P', (), {'seed': 1})()), world, steps=60)
    assert first.log == second.log and len(first.log) == 60
