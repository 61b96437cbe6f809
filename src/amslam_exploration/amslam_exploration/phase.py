"""The exploration phase as a pure core: a policy, the augmentation and the stop conditions,
driving the world through a port (no ROS).

    phase = ExplorationPhase(driver, world)          # world: an ExplorationWorld
    result = phase.run(ExplorationTask(goal='...'))  # ExplorationResult

Per action: observe (the agent's map pose, horizon, the explored area and the navigable map of
that step), decide (:meth:`ExplorationDriver.next_action`), execute it through the world, report
the outcome. Nothing runs ahead of the world, so the same seed gives the same episode. Stops when
the policy says Stop after its last subgoal, after ``max_failures`` failed actions or
``max_steps`` actions (injected ones included), or when the world ends the episode.
exploration_node implements :class:`ExplorationWorld` with topics; tests with a fake.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from amslam_common.map_frame import MapPose
from amslam_common.stage_timer import StageTimer

from .augmentation import STOP
from .driver import ExplorationDriver
from .policy import ExplorationObservation, ExplorationTask

# The driver's stop reasons as /amslam/exploration/run reports them (the constants STOP_* of
# amslam_msgs/srv/Explore; a test checks they agree).
STOP_REASONS = {'stop': 'stop', 'failures': 'failures', 'steps': 'budget'}
STOP_ERROR = 'error'



class ExplorationWorldError(RuntimeError):
    """The world could not answer (no agent state, no map in time): the phase ends in error."""


@dataclass(frozen=True)
class AgentView:
    """The agent after a step, as the exploration phase needs it (``stamp_ns``: the step's
    stamp, so that the world can wait for the maps made from it)."""

    pose: MapPose
    horizon_deg: int
    step_count: int
    episode_done: bool = False
    last_action: str = ''
    last_action_success: bool = True
    stamp_ns: int = 0


@dataclass(frozen=True)
class StepMaps:
    """The maps of one step: ``navigable`` bool [G, G] (map frame) and the egocentric explored
    area float32 [G, G] at the agent's pose."""

    navigable: np.ndarray
    explored_egocentric: np.ndarray


class ExplorationWorld(ABC):
    """What the phase needs from the world (exploration_node: topics and commands)."""

    @abstractmethod
    def start(self) -> AgentView:
        """The agent's current state when the phase begins."""

    @abstractmethod
    def maps(self, agent: AgentView) -> StepMaps:
        """The maps made from the agent's step (waits for them)."""

    @abstractmethod
    def execute(self, action: str, injected: bool) -> AgentView:
        """Do one action and return the state that answers it."""

    @abstractmethod
    def announce_stop(self) -> None:
        """Tell the graph the policy stopped (a Stop command; the simulator does nothing)."""


@dataclass(frozen=True)
class ExplorationResult:
    """What one phase did (the fields of the Explore response)."""

    stop_reason: str
    steps: int
    policy_steps: int
    failures: int
    coverage: int
    coverage_efficiency: float
    episode_done: bool


class ExplorationPhase:
    """One exploration phase of a task (see the module docstring)."""

    def __init__(self, driver: ExplorationDriver, world: ExplorationWorld,
                 timer: StageTimer | None = None) -> None:
        self.driver = driver
        self.world = world
        self.timer = timer if timer is not None else StageTimer('step')

    def run(self, task: ExplorationTask) -> ExplorationResult:
        agent = self.world.start()
        if agent.episode_done:
            raise ExplorationWorldError('the episode is already over (episode_done)')
        driver, timer = self.driver, self.timer
        driver.reset(task, agent.pose)
        while True:
            with timer('wait for the map'):
                maps = self.world.maps(agent)
            with timer('decide'):
                action = driver.next_action(ExplorationObservation(
                    agent.pose, agent.horizon_deg, maps.explored_egocentric, maps.navigable,
                    last_action=agent.last_action or None,
                    last_action_success=agent.last_action_success))
            if action is None:
                break
            with timer('wait for the simulator'):
                agent = self.world.execute(action.action, action.injected)
            driver.report(agent.last_action_success, agent.pose)
            timer.count()
            if agent.episode_done:
                break
        if driver.stop_reason == 'stop':
            self.world.announce_stop()
        coverage = driver.coverage
        return ExplorationResult(
            STOP_REASONS.get(driver.stop_reason or '', 'budget'), driver.budget.steps,
            coverage.policy_steps, driver.budget.failures, coverage.coverage,
            coverage.efficiency, agent.episode_done)


__all__ = ['STOP', 'AgentView', 'ExplorationPhase', 'ExplorationResult', 'ExplorationWorld',
           'ExplorationWorldError', 'StepMaps']
