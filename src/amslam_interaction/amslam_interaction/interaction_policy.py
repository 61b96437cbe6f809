"""Object interaction in the execution phase: low-level actions per subgoal, and their masks.

The paper's Object Interaction Transformer maps an interaction subgoal's instruction and the
current view to low-level actions and masks: a :class:`ClosedLoopPolicy` (one action at a time;
``interaction_policy: transformer``, :mod:`amslam_interaction.interaction_transformer`).
:class:`OracleInteractionPolicy` (ORACLE) plans the whole subgoal ahead with ALFRED's expert
decomposition of each subgoal type, e.g. HeatObject = OpenObject Microwave, PutObject
Microwave, CloseObject Microwave, ToggleObjectOn Microwave, ToggleObjectOff Microwave,
OpenObject Microwave, PickupObject <object>, CloseObject Microwave;
ALFRED plans OpenObject / CloseObject around putting into, and picking up from, an openable
receptacle. With the oracle subgoals' ``object_ids`` (the instances the expert planned) every
step names its instance, and the receptacle to open is the one the expert opened: the instance
the preceding navigation's pose is for, when that is a closed openable other than the object
(the Cabinet that hides the Bowl). Without ids (parser subgoals) the types decide, as above.
Masks come from a :class:`MaskSource`; :class:`OracleMaskSource` (ORACLE) returns the
simulator's ground-truth mask of the preferred instance, else of the largest visible instance
of the type (``/sim/gt/object_mask``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from amslam_common.objects import KINDS
from amslam_mapping.observations import Detection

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
    appliance), so its mask is asked for that instance first. ``object_id``: the instance whose
    mask is asked for first (ORACLE ids; empty: any instance of the type). ``alternatives``:
    other types the mask may cover when none of ``object_type`` is to be had, most probable
    first (a learned policy's next guesses).
    """

    action: str
    object_type: str
    reacquire: bool = False
    object_id: str = ''
    alternatives: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f'{self.action} {self.object_type}'


@dataclass(frozen=True)
class InteractionContext:
    """What the policy may use besides the subgoal: the hand and the last navigation goal."""

    held_type: str = ''
    held_id: str = ''
    nav_target: str = ''
    nav_container: str = ''
    nav_object_ids: tuple[str, ...] = ()


class InteractionPolicy(ABC):
    """Interaction subgoal -> low-level actions with the object type of each mask."""

    name: str = ''

    @abstractmethod
    def plan(self, subgoal: Subgoal, context: InteractionContext) -> list[InteractionStep]:
        """The actions of one interaction subgoal; InteractionPlanError if it has none."""


class ClosedLoopPolicy(InteractionPolicy):
    """An interaction policy that chooses one action at a time from what it sees (a learned
    policy): the phase calls :meth:`start` once per subgoal, :meth:`next_step` before each
    action (on the current view) and :meth:`done` after each action that succeeded. It makes no
    plan ahead: :meth:`plan` raises InteractionPlanError."""

    def plan(self, subgoal: Subgoal, context: InteractionContext) -> list[InteractionStep]:
        raise InteractionPlanError(f'the {self.name} policy acts one step at a time')

    @abstractmethod
    def start(self, subgoal: Subgoal, context: InteractionContext) -> None:
        """Begin ``subgoal`` (forget the previous one's steps); InteractionPlanError if it
        cannot be done."""

    @abstractmethod
    def next_step(self) -> InteractionStep | None:
        """The next action on the current view; None when the subgoal is done.
        InteractionPlanError when no action can be chosen (no camera image)."""

    @abstractmethod
    def done(self, step: InteractionStep) -> None:
        """``step`` (the last :meth:`next_step`, with the type its mask covered) succeeded."""


def is_openable(object_type: str) -> bool:
    """True for receptacles with a door or lid (Fridge, Microwave, Cabinet, Drawer, Safe, Box)."""
    kind = KINDS.get(object_type)
    return kind is not None and kind.openable


def type_of_id(object_id: str) -> str:
    """The object type of an ALFRED objectId (``Cabinet|+0.26|+4.62|+0.43`` -> Cabinet)."""
    return object_id.split('|', 1)[0]


def _around_openable(receptacle: str, steps: list[InteractionStep],
                     receptacle_id: str = '') -> list[InteractionStep]:
    if not is_openable(receptacle):
        return steps
    return [InteractionStep('OpenObject', receptacle, object_id=receptacle_id), *steps,
            InteractionStep('CloseObject', receptacle, object_id=receptacle_id)]


def _nth_id(subgoal: Subgoal, k: int) -> str:
    return subgoal.object_ids[k] if len(subgoal.object_ids) > k else ''


def opened_first(context: InteractionContext, object_id: str) -> str:
    """The closed openable the expert opened before acting on ``object_id``: the instance the
    last navigation's pose is for, when it is an openable other than the object ('' if none)."""
    lead = context.nav_object_ids[0] if context.nav_object_ids else ''
    if lead and lead != object_id and is_openable(type_of_id(lead)):
        return lead
    return ''


class OracleInteractionPolicy(InteractionPolicy):
    """ORACLE: ALFRED's expert decomposition of each interaction subgoal type (no learning).

    Objects come from the subgoal's own fields, else from the context: the object of a Pickup
    / Slice / Toggle is the last navigation target, the receptacle of a Put is the last
    navigation target, the object of Heat / Cool / Clean / Put is the held one. With ORACLE
    ``object_ids`` each step prefers its planned instance, and a Pickup / Slice / Put opens
    (and closes again) what the expert opened first (:func:`opened_first`) instead of
    guessing from the container type.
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
        return self._hidden(sg, ctx, InteractionStep('PickupObject', obj,
                                                     object_id=_nth_id(sg, 0)))

    def _hidden(self, sg: Subgoal, ctx: InteractionContext,
                step: InteractionStep) -> list[InteractionStep]:
        """``step`` on an object that may stand in an openable: wrapped in Open / Close."""
        if step.object_id and ctx.nav_object_ids:
            hider = opened_first(ctx, step.object_id)
            return _around_openable(type_of_id(hider), [step], hider) if hider else [step]
        container = sg.container or (ctx.nav_container if ctx.nav_target == step.object_type
                                     else '')
        return _around_openable(container, [step])

    def _put(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        receptacle = sg.receptacle or ctx.nav_target
        receptacle = self._need(receptacle, 'receptacle to put into', sg)
        recep_id = _nth_id(sg, 1)
        steps = _around_openable(receptacle, [InteractionStep('PutObject', receptacle,
                                                              object_id=recep_id)], recep_id)
        hider = opened_first(ctx, recep_id) if recep_id else ''
        return _around_openable(type_of_id(hider), steps, hider) if hider else steps

    def _held_object(self, sg: Subgoal, ctx: InteractionContext) -> str:
        return self._need(sg.target or ctx.held_type, 'object (nothing held)', sg)

    def _appliance(self, sg: Subgoal, ctx: InteractionContext, appliance: str,
                   between: list[str]) -> list[InteractionStep]:
        """Open, Put, Close, ``between`` (on the appliance), Open, Pickup the object, Close."""
        obj = self._held_object(sg, ctx)
        a_id, obj_id = _nth_id(sg, 1), _nth_id(sg, 0)
        on_appliance = ['OpenObject', 'PutObject', 'CloseObject', *between, 'OpenObject']
        return [*(InteractionStep(action, appliance, object_id=a_id) for action in on_appliance),
                InteractionStep('PickupObject', obj, reacquire=True, object_id=obj_id),
                InteractionStep('CloseObject', appliance, object_id=a_id)]

    def _heat(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        return self._appliance(sg, ctx, MICROWAVE, ['ToggleObjectOn', 'ToggleObjectOff'])

    def _cool(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        return self._appliance(sg, ctx, FRIDGE, [])

    def _clean(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        obj = self._held_object(sg, ctx)
        sink, faucet = _nth_id(sg, 1), _nth_id(sg, 2)
        return [InteractionStep('PutObject', SINK, object_id=sink),
                InteractionStep('ToggleObjectOn', FAUCET, object_id=faucet),
                InteractionStep('ToggleObjectOff', FAUCET, object_id=faucet),
                InteractionStep('PickupObject', obj, reacquire=True, object_id=_nth_id(sg, 0))]

    def _slice(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        obj = self._need(sg.target or ctx.nav_target, 'object to slice', sg)
        step = InteractionStep('SliceObject', obj, object_id=_nth_id(sg, 0))
        if not step.object_id:
            return [step]
        return self._hidden(sg, ctx, step)

    def _toggle(self, sg: Subgoal, ctx: InteractionContext) -> list[InteractionStep]:
        obj = self._need(sg.target or ctx.nav_target, 'object to toggle', sg)
        return [InteractionStep('ToggleObjectOn', obj, object_id=_nth_id(sg, 0))]


# --------------------------------------------------------------------------------- masks


@dataclass(frozen=True)
class MaskReply:
    """What a mask query returned: the mask ``bool [H, W]`` and instance, or why there is none."""

    success: bool
    message: str = ''
    object_id: str = ''
    mask: np.ndarray | None = None


class MaskFetch(Protocol):
    """``fetch(object_type, prefer_object_id, exclude_object_ids) -> MaskReply``."""

    def __call__(self, object_type: str, prefer_object_id: str,
                 exclude_object_ids: Sequence[str] = ()) -> MaskReply: ...


class MaskSource(ABC):
    """Masks of object types in the current view (a detector, or the simulator's oracle)."""

    name: str = ''

    def __init__(self) -> None:
        self.last_message = ''

    @abstractmethod
    def mask(self, object_type: str, prefer_object_id: str = '',
             exclude_object_ids: Sequence[str] = ()) -> Detection | None:
        """The best mask of ``object_type`` now, never one of the instances
        ``exclude_object_ids`` (None if not visible; see ``last_message``)."""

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
        fetch: ``fetch(object_type, prefer_object_id, exclude_object_ids) -> MaskReply``.
    """

    name = 'oracle'

    def __init__(self, fetch: MaskFetch) -> None:
        super().__init__()
        self.fetch = fetch

    def mask(self, object_type: str, prefer_object_id: str = '',
             exclude_object_ids: Sequence[str] = ()) -> Detection | None:
        reply = self.fetch(object_type, prefer_object_id, tuple(exclude_object_ids))
        self.last_message = reply.message
        if not reply.success or reply.mask is None or not reply.mask.any():
            return None
        return Detection(object_type, np.asarray(reply.mask, dtype=bool), 1.0,
                         reply.object_id or None)
