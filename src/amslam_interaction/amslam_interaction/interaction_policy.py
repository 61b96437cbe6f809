"""Object interaction in the execution phase: low-level actions per subgoal, and their masks.

The paper's Object Interaction Transformer maps an interaction subgoal's instruction and the
current view to low-level actions and masks. Until it exists, :class:`OracleInteractionPolicy`
(ORACLE) stands in with ALFRED's expert decomposition of each subgoal type, e.g. HeatObject =
OpenObject Microwave, PutObject Microwave, CloseObject Microwave, ToggleObjectOn Microwave,
ToggleObjectOff Microwave, OpenObject Microwave, PickupObject <object>, CloseObject Microwave;
ALFRED plans OpenObject / CloseObject around putting into, and picking up from, an openable
receptacle. Masks come from a :class:`MaskSource`; :class:`OracleMaskSource` (ORACLE) returns the
simulator's ground-truth mask of the object type (``/sim/gt/object_mask``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from amslam_mapping.observations import Detection
from amslam_sim.catalogue import KINDS

from .subgoal_source import Subgoal

MICROWAVE = 'Microwave'
FRIDGE = 'Fridge'
SINK = 'SinkBasin'
FAUCET = 'Faucet'


class InteractionPlanError(ValueError):
    """The subgoal cannot be turned into actions (a navigation subgoal, no object, ...)."""


@dataclass(frozen=True)
class InteractionStep:
    """One low-level interaction: the action and the object type its mask should cover.

    ``reacquire``: pick up again the object held when the subgoal started (after a Put into an
    appliance), so its mask is asked for that instance first.
    """

    action: str
    object_type: str
    reacquire: bool = False

    def __str__(self) -> str:
        return f'{self.action} {self.object_type}'


@dataclass(frozen=True)
class InteractionContext:
    """What the policy may use besides the subgoal: the hand and the last navigation goal."""

    held_type: str = ''
    held_id: str = ''
    nav_target: str = ''
    nav_container: str = ''


class InteractionPolicy(ABC):
    """Interaction subgoal -> low-level actions with the object type of each mask."""

    name: str = ''

    @abstractmethod
    def plan(self, subgoal: Subgoal, context: InteractionContext) -> list[InteractionStep]:
        """The actions of one interaction subgoal; InteractionPlanError if it has none."""


def is_openable(object_type: str) -> bool:
    """True for receptacles with a door or lid (Fridge, Microwave, Cabinet, Drawer, Safe, Box)."""
    kind = KINDS.get(object_type)
    return kind is not None and kind.openable


def _around_openable(receptacle: str, steps: list[InteractionStep]) -> list[InteractionStep]:
    if not is_openable(receptacle):
        return steps
    return [InteractionStep('OpenObject', receptacle), *steps,
            InteractionStep('CloseObject', receptacle)]


class OracleInteractionPolicy(InteractionPolicy):
    """ORACLE: ALFRED's expert decomposition of each interaction subgoal type (no learning).

    Objects come from the subgoal's own fields, else from the context: the object of a Pickup
    / Slice / Toggle is the last navigation target, the receptacle of a Put is the last
    navigation target, the object of Heat / Cool / Clean / Put is the held one.
    """

    name = 'oracle'

    def plan(self, subgoal: Subgoal, context: InteractionContext) -> list[InteractionStep]:
        handler = self._handlers().get(subgoal.type)
        if handler is None:
            raise InteractionPlanError(f'{subgoal.type!r} is not an interaction subgoal')
        return handler(subgoal, context)

    def _handlers(self) -> dict[str, Callable[[Subgoal, InteractionContext],
                                              list[InteractionStep]]]:
        return {'PickupObject': self._pickup, 'PutObject': self._put, 'HeatObject': self._heat,
                'CoolObject': self._cool, 'CleanObject': self._clean,
                'SliceObject': self._slice, 'ToggleObject': self._toggle}

    @staticmethod
    def _need(value: str, what: str, subgoal: Subgoal) -> str:
        if not value:
            raise InteractionPlanError(f'{subgoal.type} (subgoal {subgoal.index}): no {what}')
        return value

    def _pickup(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        obj = self._need(sg.target or ctx.nav_target, 'object to pick up', sg)
        container = sg.container or (ctx.nav_container if ctx.nav_target == obj else '')
        return _around_openable(container, [InteractionStep('PickupObject', obj)])

    def _put(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        receptacle = sg.receptacle or ctx.nav_target
        receptacle = self._need(receptacle, 'receptacle to put into', sg)
        return _around_openable(receptacle, [InteractionStep('PutObject', receptacle)])

    def _held_object(self, sg: Subgoal, ctx: InteractionContext) -> str:
        return self._need(sg.target or ctx.held_type, 'object (nothing held)', sg)

    def _heat(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        obj = self._held_object(sg, ctx)
        m = MICROWAVE
        return [InteractionStep('OpenObject', m), InteractionStep('PutObject', m),
                InteractionStep('CloseObject', m), InteractionStep('ToggleObjectOn', m),
                InteractionStep('ToggleObjectOff', m), InteractionStep('OpenObject', m),
                InteractionStep('PickupObject', obj, reacquire=True),
                InteractionStep('CloseObject', m)]

    def _cool(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        obj = self._held_object(sg, ctx)
        f = FRIDGE
        return [InteractionStep('OpenObject', f), InteractionStep('PutObject', f),
                InteractionStep('CloseObject', f), InteractionStep('OpenObject', f),
                InteractionStep('PickupObject', obj, reacquire=True),
                InteractionStep('CloseObject', f)]

    def _clean(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        obj = self._held_object(sg, ctx)
        return [InteractionStep('PutObject', SINK), InteractionStep('ToggleObjectOn', FAUCET),
                InteractionStep('ToggleObjectOff', FAUCET),
                InteractionStep('PickupObject', obj, reacquire=True)]

    def _slice(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        obj = self._need(sg.target or ctx.nav_target, 'object to slice', sg)
        return [InteractionStep('SliceObject', obj)]

    def _toggle(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        obj = self._need(sg.target or ctx.nav_target, 'object to toggle', sg)
        return [InteractionStep('ToggleObjectOn', obj)]


# --------------------------------------------------------------------------------- masks


@dataclass(frozen=True)
class MaskReply:
    """What a mask query returned: the mask ``bool [H, W]`` and instance, or why there is none."""

    success: bool
    message: str = ''
    object_id: str = ''
    mask: np.ndarray | None = None


class MaskSource(ABC):
    """Masks of object types in the current view (a detector, or the simulator's oracle)."""

    name: str = ''

    def __init__(self) -> None:
        self.last_message = ''

    @abstractmethod
    def mask(self, object_type: str, prefer_object_id: str = '') -> Detection | None:
        """The best mask of ``object_type`` now (None if not visible; see ``last_message``)."""

    def detect(self, object_types: Iterable[str]) -> list[Detection]:
        """One detection per visible type (for the horizon search)."""
        out = []
        for t in object_types:
            det = self.mask(t)
            if det is not None:
                out.append(det)
        return out


class OracleMaskSource(MaskSource):
    """ORACLE: ground-truth instance masks (``/sim/gt/object_mask``), confidence 1.

    Args:
        fetch: ``fetch(object_type, prefer_object_id) -> MaskReply``.
    """

    name = 'oracle'

    def __init__(self, fetch: Callable[[str, str], MaskReply]) -> None:
        super().__init__()
        self.fetch = fetch

    def mask(self, object_type: str, prefer_object_id: str = '') -> Detection | None:
        reply = self.fetch(object_type, prefer_object_id)
        self.last_message = reply.message
        if not reply.success or reply.mask is None or not reply.mask.any():
            return None
        return Detection(object_type, np.asarray(reply.mask, dtype=bool), 1.0,
                         reply.object_id or None)
