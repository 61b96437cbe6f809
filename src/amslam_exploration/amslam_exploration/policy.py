"""The exploration policy interface (random, the multimodal transformer, semantic search).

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
        target: the object type the subgoal goes to, as the target object parser reads the
            instructions ('' when unknown).
        container: the receptacle type it stands in, as the parser reads it ('' for none).
    """

    instruction: str
    next_instruction: str | None = None
    target: str = ''
    container: str = ''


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
        semantic: the semantic map's confidences ``float32 [C, G, G]`` (channels
            ``amslam_common.vocabulary.MAP_CHANNELS``, map frame), when available.
        sighted: the object types the small-object store has a confident sighting of.
        sightings: per sighted type, its best sighting (the one the planner navigates to):
            the map pose ``(row, col, rot)`` it was taken from and its mask area (pixels).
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
    semantic: np.ndarray | None = None
    sighted: frozenset[str] = frozenset()
    sightings: dict[str, tuple[int, int, int, int]] = field(default_factory=dict)


class ExplorationPolicy(ABC):
    """Interface of exploration policies (learned multimodal, random, ...).

    ``explores``: False for the policy that skips the exploration phase altogether (``none``:
    not even the initial spin). ``frame_horizon_deg``: the horizon of the frames the policy
    wants in ``observation.frame`` (the phase keeps the latest frame at that horizon of the
    current pose; None: no frames). ``uses_subgoals``: the policy reads the task's navigation
    subgoals (the node then parses the instructions).
    """

    explores: bool = True
    frame_horizon_deg: int | None = None
    uses_subgoals: bool = False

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
POLICIES.register_lazy('multimodal', 'amslam_exploration.multimodal.policy:from_parameters',
                       'the multimodal exploration transformer (language, frames, past actions, '
                       'explored area; checkpoint multimodal_checkpoint)')
POLICIES.register_lazy('semantic-search', 'amslam_exploration.semantic_search:from_parameters',
                       'search where the target is likely (a location prior learned from ALFRED '
                       'train scenes; beyond the paper)')
POLICIES.register_lazy('multimodal-search', 'amslam_exploration.combined:from_parameters',
                       'the multimodal transformer, with the semantic search deciding when a '
                       'subgoal is done and taking over after an early Stop (beyond the paper)')
