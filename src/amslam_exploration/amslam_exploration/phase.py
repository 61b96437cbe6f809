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
from dataclasses import dataclass, field

import numpy as np

from amslam_common.map_frame import MapPose
from amslam_common.stage_timer import StageTimer
from amslam_mapping.observations import CameraFrame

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
    """The maps of one step: ``navigable`` bool [G, G] (map frame), the egocentric explored
    area float32 [G, G] at the agent's pose, the semantic map's confidences float32 [C, G, G]
    (when the world has them) and the small-object store's best sightings (type -> the map pose
    ``(row, col, rot)`` it was seen from and its mask area in pixels)."""

    navigable: np.ndarray
    explored_egocentric: np.ndarray
    semantic: np.ndarray | None = None
    sightings: dict[str, tuple[int, int, int, int]] = field(default_factory=dict)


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

    def image(self, agent: AgentView) -> np.ndarray | None:
        """The camera image ``uint8 [H, W, 3]`` of the agent's step (None: the world has none;
        asked only for policies with a ``frame_horizon_deg``)."""
        return None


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
        frames = _FrameKeeper(self.world, driver.policy.frame_horizon_deg)
        frames.saw(agent)
        while True:
            with timer('wait for the map'):
                maps = self.world.maps(agent)
            with timer('decide'):
                action = driver.next_action(ExplorationObservation(
                    agent.pose, agent.horizon_deg, maps.explored_egocentric, maps.navigable,
                    frame=frames.frame(agent) if driver.policy_turn else None,
                    last_action=agent.last_action or None,
                    last_action_success=agent.last_action_success,
                    semantic=maps.semantic, sighted=frozenset(maps.sightings),
                    sightings=maps.sightings))
            if action is None:
                break
            with timer('wait for the simulator'):
                agent = self.world.execute(action.action, action.injected)
            frames.saw(agent)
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


class _FrameKeeper:
    """The latest frame at the policy's horizon, and the pose it was taken at (the zigzag shows
    every pose at 15, 30 and 45 deg, so at a policy step the 30-deg frame of its pose is the one
    taken one step before)."""

    def __init__(self, world: ExplorationWorld, horizon: int | None) -> None:
        self.world = world
        self.horizon = horizon
        self.kept: tuple[MapPose, np.ndarray] | None = None

    def saw(self, agent: AgentView) -> None:
        if self.horizon is not None and agent.horizon_deg == self.horizon:
            image = self.world.image(agent)
            if image is not None:
                self.kept = (agent.pose, image)

    def frame(self, agent: AgentView) -> CameraFrame | None:
        """The frame for a policy decision at ``agent`` (None when the policy takes none)."""
        if self.horizon is None:
            return None
        if self.kept is not None and tuple(self.kept[0]) == tuple(agent.pose):
            return CameraFrame(self.horizon, self.kept[1])
        image = self.world.image(agent)
        return None if image is None else CameraFrame(agent.horizon_deg, image)


__all__ = ['STOP', 'AgentView', 'ExplorationPhase', 'ExplorationResult', 'ExplorationWorld',
           'ExplorationWorldError', 'StepMaps']
