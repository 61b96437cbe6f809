"""The execution phase's pluggable parts, chosen by name: subgoal sources, interaction policies
and mask sources (no rclpy).

Each entry is a factory taking the node's :class:`ExecutionWiring` (what the graph offers: the
service calls that ORACLE or parser parts need) and registered with the services it calls
(``services=...``), so that execution_node creates clients only for those: a learned
configuration has no client of an ORACLE service. Adding a learned part is one class and one
``register`` entry here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

from amslam_common.registry import Registry

from .interaction_policy import (
    InteractionPolicy,
    MaskReply,
    MaskSource,
    OracleInteractionPolicy,
    OracleMaskSource,
)
from .subgoal_source import (
    OracleSubgoalSource,
    ParserSubgoalSource,
    SubgoalSource,
    TaskSubgoalSource,
)

GT_SUBGOALS = '/sim/gt/subgoals'
GT_OBJECT_MASK = '/sim/gt/object_mask'
GT_EXPERT_NAVIGATION = '/sim/gt/expert_navigation'
PARSE_INSTRUCTION = '/amslam/parse_instruction'
PARSE_TASK = '/amslam/parse_task'
ORACLE_SERVICES = (GT_SUBGOALS, GT_OBJECT_MASK, GT_EXPERT_NAVIGATION)


class ExecutionWiring(Protocol):
    """The graph as the parts see it (execution_node implements it with service calls)."""

    def fetch_subgoals(self) -> Any:
        """ORACLE: the reply of /sim/gt/subgoals (``success``, ``message``, ``subgoals``)."""

    def parse_instruction(self, text: str, following: str) -> Any:
        """The reply of /amslam/parse_instruction for one instruction and the next."""

    def parse_task(self, goal_text: str, instructions: list[str]) -> Any:
        """The reply of /amslam/parse_task for a task's goal text and instructions."""

    def fetch_oracle_mask(self, object_type: str, prefer_object_id: str,
                          exclude_object_ids: Sequence[str] = ()) -> MaskReply:
        """ORACLE: the ground-truth mask of a type in the current frame (never one of
        ``exclude_object_ids``)."""

    def latest_image(self) -> tuple[int, Any] | None:
        """The newest /camera/image_raw frame of the current step, ``(stamp_ns, uint8 [H, W,
        3])`` (for parts registered with ``camera=True``; None when none has come)."""

    def mask_checkpoint(self) -> str:
        """The learned mask source's checkpoint file ('': the shipped one)."""

    def mask_min_confidence(self) -> float:
        """The learned mask source's least confidence of a mask it returns."""

    def mask_zoom(self) -> float:
        """The learned mask source's magnification of the frame's centre (1: none)."""

    def mask_query(self) -> float:
        """The learned mask source's type-query pixel threshold (0: no type query)."""

    def interaction_checkpoint(self) -> str:
        """The transformer interaction policy's checkpoint file ('': the shipped one)."""


SUBGOAL_SOURCES: Registry[SubgoalSource] = Registry('subgoal_source')
INTERACTION_POLICIES: Registry[InteractionPolicy] = Registry('interaction_policy')
MASK_SOURCES: Registry[MaskSource] = Registry('mask_source')


@SUBGOAL_SOURCES.register('oracle', "ORACLE: the expert's subgoals and targets",
                          services=(GT_SUBGOALS,))
def oracle_subgoals(wiring: ExecutionWiring) -> SubgoalSource:
    return OracleSubgoalSource(wiring.fetch_subgoals)


@SUBGOAL_SOURCES.register('parser', 'the learned subgoal and target object parsers, one '
                          'instruction at a time', services=(PARSE_INSTRUCTION,))
def parser_subgoals(wiring: ExecutionWiring) -> SubgoalSource:
    return ParserSubgoalSource(wiring.parse_instruction)


@SUBGOAL_SOURCES.register('task', 'the learned task reader: the goal text and every instruction '
                          'read together, over the parsers', services=(PARSE_TASK,))
def task_subgoals(wiring: ExecutionWiring) -> SubgoalSource:
    return TaskSubgoalSource(wiring.parse_task)


@INTERACTION_POLICIES.register('oracle', "ORACLE: ALFRED's expert decomposition of each "
                               'interaction subgoal', services=())
def oracle_interaction(wiring: ExecutionWiring) -> InteractionPolicy:
    return OracleInteractionPolicy()


INTERACTION_POLICIES.register_lazy(
    'transformer', 'amslam_interaction.interaction_transformer.policy:from_wiring',
    'the learned object interaction transformer: the instruction, the frames and the past '
    'actions -> the next action and the type of its mask', services=(), camera=True)


@MASK_SOURCES.register('oracle', 'ORACLE: ground-truth instance masks', services=(GT_OBJECT_MASK,))
def oracle_masks(wiring: ExecutionWiring) -> MaskSource:
    return OracleMaskSource(wiring.fetch_oracle_mask)


MASK_SOURCES.register_lazy('learned', 'amslam_interaction.learned_masks:from_wiring',
                           'the learned instance segmenter on the latest camera image',
                           services=(), camera=True)


def services_of(registry: Registry[Any], name: str) -> tuple[str, ...]:
    """The services the part ``name`` of ``registry`` calls."""
    return tuple(registry.meta(name).get('services', ()))


def needs_camera(registry: Registry[Any], name: str) -> bool:
    """True when the part ``name`` of ``registry`` reads the camera image."""
    return bool(registry.meta(name).get('camera', False))
