"""High-level plans: ALFRED's subgoal sequences of the seven task types, and what each subgoal
expands to in interaction actions.

A plan is a list of :class:`PlanStep` over concrete instances. Task level (a GotoLocation before
each new place, as ALFRED's expert plans them)::

    pick_and_place_simple      Goto O, Pickup O, Goto P, Put O P
    pick_two_obj_and_place     the same twice (two instances of O, the same P)
    look_at_obj_in_light       Goto O, Pickup O, Goto L, Toggle L
    pick_{clean,heat,cool}...  Goto O, Pickup O, Goto A, Clean/Heat/Cool O, Goto P, Put O P
                               (A: the SinkBasin, Microwave or Fridge)
    ..._with_movable_recep     Goto O, Pickup O, Goto M, Put O M, Pickup M, Goto P, Put M P

Sliced variants start with Goto K, Pickup K (a Knife or ButterKnife), Goto O, Slice O, then put
the knife down (on O's receptacle when it takes knives: Put K there; else Goto R, Put K R,
Goto O) and pick a slice (Pickup piece of O), then go on as above.

Subgoal level (:func:`primitives`, from the state when the subgoal starts)::

    Pickup X    [Open C] Pickup X [Close C]       C: the closed openable that hides X
    Put X R     [Open C] [Open R] Put R [Close R] [Close C]
                                              R openable: ALFRED closes it again; C: the
                                              closed openable that hides R
    Heat X      Open MW, Put MW, Close MW, ToggleOn MW, ToggleOff MW, Open MW, Pickup X, Close MW
    Cool X      Open F, Put F, Close F, Open F, Pickup X, Close F
    Clean X     Put SinkBasin, ToggleOn Faucet, ToggleOff Faucet, Pickup X
    Slice X     [Open C] Slice X [Close C]
    Toggle L    ToggleOn L
"""

from __future__ import annotations

from dataclasses import dataclass

from amslam_sim.world.scene import Scene, SceneObject

GOTO = 'GotoLocation'
Primitive = tuple[str, str]  # (action, objectId)


@dataclass(frozen=True)
class PlanStep:
    """One subgoal over instances.

    ``obj``: the object picked / put / heated / cooled / cleaned / sliced / toggled (for a
    Pickup of a slice: empty, and ``piece_of`` names the sliced object whose piece to take);
    ``recep``: where Put puts it, or the appliance of Heat / Cool / Clean (the SinkBasin);
    ``tool``: the Faucet of Clean, the knife of Slice. GotoLocation steps leave all empty: they
    lead to wherever the next step starts.
    """

    type: str
    obj: str = ''
    recep: str = ''
    tool: str = ''
    piece_of: str = ''


def goto() -> PlanStep:
    return PlanStep(GOTO)


def hiding_container(scene: Scene, obj: SceneObject) -> SceneObject | None:
    """The outermost closed openable receptacle the object is in (None: it can be seen)."""
    hider = None
    for anc in scene.ancestors(obj.object_id):
        if anc.kind.openable and not anc.is_open:
            hider = anc
    return hider


def _wrap_open(scene: Scene, obj: SceneObject, core: list[Primitive]) -> list[Primitive]:
    hider = hiding_container(scene, obj)
    if hider is None:
        return core
    return [('OpenObject', hider.object_id), *core, ('CloseObject', hider.object_id)]


def primitives(step: PlanStep, scene: Scene, obj_id: str) -> list[Primitive]:
    """Interaction actions of a (non-navigation) step in the current state; ``obj_id`` is the
    resolved object (``step.obj`` or the chosen piece)."""
    t = step.type
    if t == 'PickupObject':
        return _wrap_open(scene, scene.get(obj_id), [('PickupObject', obj_id)])
    if t == 'SliceObject':
        return _wrap_open(scene, scene.get(obj_id), [('SliceObject', obj_id)])
    if t == 'ToggleObject':
        return [('ToggleObjectOn', obj_id)]
    if t == 'PutObject':
        recep = scene.get(step.recep)
        core: list[Primitive] = [('PutObject', recep.object_id)]
        if recep.kind.openable:
            first = [] if recep.is_open else [('OpenObject', recep.object_id)]
            core = [*first, *core, ('CloseObject', recep.object_id)]
        return _wrap_open(scene, recep, core)
    if t == 'HeatObject':
        mw = scene.get(step.recep)
        first = [] if mw.is_open else [('OpenObject', mw.object_id)]
        return [*first, ('PutObject', mw.object_id), ('CloseObject', mw.object_id),
                ('ToggleObjectOn', mw.object_id), ('ToggleObjectOff', mw.object_id),
                ('OpenObject', mw.object_id), ('PickupObject', obj_id),
                ('CloseObject', mw.object_id)]
    if t == 'CoolObject':
        fridge = scene.get(step.recep)
        first = [] if fridge.is_open else [('OpenObject', fridge.object_id)]
        return [*first, ('PutObject', fridge.object_id), ('CloseObject', fridge.object_id),
                ('OpenObject', fridge.object_id), ('PickupObject', obj_id),
                ('CloseObject', fridge.object_id)]
    if t == 'CleanObject':
        faucet = scene.get(step.tool)
        first = [('ToggleObjectOff', faucet.object_id)] if faucet.is_toggled else []
        return [*first, ('PutObject', step.recep), ('ToggleObjectOn', faucet.object_id),
                ('ToggleObjectOff', faucet.object_id), ('PickupObject', obj_id)]
    raise ValueError(f'no primitives for subgoal type {t!r}')


def task_plan(task_type: str, ids: dict[str, str], sliced: bool,
              knife_drop: str = '', knife_drop_here: bool = False) -> list[PlanStep]:
    """The plan of a task over chosen instances.

    ``ids``: ``obj`` (and ``obj2`` for pick_two), ``parent``, ``mrecep``, ``lamp``,
    ``appliance`` (SinkBasin / Microwave / Fridge), ``faucet``, ``knife``. With ``sliced``, the
    knife is put on ``knife_drop``, right where it sliced when ``knife_drop_here``.
    """
    o = ids['obj']
    steps: list[PlanStep] = []
    piece = ''
    if sliced:
        k = ids['knife']
        steps += [goto(), PlanStep('PickupObject', k), goto(), PlanStep('SliceObject', o, tool=k)]
        if not knife_drop_here:
            steps.append(goto())
        steps.append(PlanStep('PutObject', k, recep=knife_drop))
        if not knife_drop_here:
            steps.append(goto())
        steps.append(PlanStep('PickupObject', '', piece_of=o))
        piece, o = o, ''
    else:
        steps += [goto(), PlanStep('PickupObject', o)]
    p = ids.get('parent', '')
    if task_type == 'pick_and_place_simple':
        steps += [goto(), PlanStep('PutObject', o, recep=p)]
    elif task_type == 'pick_two_obj_and_place':
        steps += [goto(), PlanStep('PutObject', o, recep=p), goto()]
        steps.append(PlanStep('PickupObject', '', piece_of=piece) if sliced
                     else PlanStep('PickupObject', ids['obj2']))
        steps += [goto(), PlanStep('PutObject', ids.get('obj2', ''), recep=p)]
    elif task_type == 'look_at_obj_in_light':
        steps += [goto(), PlanStep('ToggleObject', ids['lamp'])]
    elif task_type in APPLIANCE_STEP:
        steps += [goto(), PlanStep(APPLIANCE_STEP[task_type], o, recep=ids['appliance'],
                                   tool=ids.get('faucet', '')),
                  goto(), PlanStep('PutObject', o, recep=p)]
    elif task_type == 'pick_and_place_with_movable_recep':
        m = ids['mrecep']
        steps += [goto(), PlanStep('PutObject', o, recep=m), PlanStep('PickupObject', m),
                  goto(), PlanStep('PutObject', m, recep=p)]
    else:
        raise ValueError(f'unknown task type {task_type!r}')
    return steps


APPLIANCE_STEP: dict[str, str] = {
    'pick_clean_then_place_in_recep': 'CleanObject',
    'pick_heat_then_place_in_recep': 'HeatObject',
    'pick_cool_then_place_in_recep': 'CoolObject',
}
APPLIANCE_TYPE: dict[str, str] = {
    'pick_clean_then_place_in_recep': 'SinkBasin',
    'pick_heat_then_place_in_recep': 'Microwave',
    'pick_cool_then_place_in_recep': 'Fridge',
}
