"""The exploration policy interface (the multimodal exploration transformer implements it later).

A policy predicts one exploration action at a time, ``MoveAhead`` / ``RotateLeft`` /
``RotateRight`` or ``Stop`` (end of the current navigation subgoal's exploration). It only sees
its own steps: the augmentation's injected actions are executed by the driver between calls.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from amslam_common.map_frame import MapPose
from amslam_common.registry import Registry
from amslam_mapping.observations import CameraFrame


@dataclass(frozen=True)
class ExplorationSubgoal:
    """The language guiding one navigation subgoal's exploration.

    Attributes:
        instruction: low-level instruction of the navigation subgoal.
        next_instruction: instruction of the following (interaction) subgoal, if any.
    """

    instruction: str
    next_instruction: str | None = None


@dataclass(frozen=True)
class ExplorationTask:
    """A task's exploration inputs: the goal text and its navigation subgoals, in order."""

    goal: str = ''
    subgoals: tuple[ExplorationSubgoal, ...] = field(default_factory=tuple)


@dataclass
class ExplorationObservation:
    """What a policy sees at one of its steps.

    Attributes:
        map_pose: agent map pose ``(row, col, rot)``.
        horizon_deg: current horizon, deg.
        explored_area: egocentric explored-area map ``float32 [G, G]`` (agent at the centre
            facing up, marked 2; see amslam_mapping.explored_area).
        navigable: post-processed navigable map ``bool [G, G]`` (map frame), when available.
        frame: the current camera frame, when available.
        last_action: the last executed action (possibly injected), None at the start.
        last_action_success: whether it succeeded.
        subgoal_index: index of the navigation subgoal being explored.
        step: augmented exploration steps executed so far.
    """

    map_pose: MapPose
    horizon_deg: int
    explored_area: np.ndarray | None = None
    navigable: np.ndarray | None = None
    frame: CameraFrame | None = None
    last_action: str | None = None
    last_action_success: bool = True
    subgoal_index: int = 0
    step: int = 0


class ExplorationPolicy(ABC):
    """Interface of exploration policies (learned multimodal, random, ...).

    ``explores``: False for the policy that skips the exploration phase altogether (``none``:
    not even the initial spin).
    """

    explores: bool = True

    @abstractmethod
    def reset(self, task: ExplorationTask) -> None:
        """Start a new task's exploration phase."""

    def start_subgoal(self, index: int) -> None:  # noqa: B027 - optional hook
        """Called when exploration moves on to navigation subgoal ``index`` (after a Stop)."""

    @abstractmethod
    def act(self, observation: ExplorationObservation) -> str:
        """Next exploration action: MoveAhead, RotateLeft, RotateRight or Stop."""


POLICIES: Registry[ExplorationPolicy] = Registry('exploration policy')
"""The exploration policies by name; factories take the exploration node's parameters."""


class NoExploration(ExplorationPolicy):
    """``policy: none``: no exploration phase (expert-navigation variants)."""

    explores = False

    def reset(self, task: ExplorationTask) -> None:
        pass

    def act(self, observation: ExplorationObservation) -> str:
        return 'Stop'


@POLICIES.register('none', 'no exploration phase')
def no_exploration(settings: Any) -> ExplorationPolicy:
    return NoExploration()


POLICIES.register_lazy('random', 'amslam_exploration.random_exploration:random_policy',
                       "random boundary-point exploration (the paper's Ablation I)")
