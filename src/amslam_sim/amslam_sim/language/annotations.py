"""Language annotations of procedural tasks: a high-level goal and one step-by-step instruction
per subgoal, in the style of ALFRED's human annotations (templates written for this project).

Variety comes from synonyms (:mod:`amslam_sim.language.lexicon`), several templates per subgoal
type, word order, optional details (colour, the receptacle an object is on, a neighbouring object, a
landmark near the destination, where the destination lies at the start) and occasional noise
(a missing period, lower case, a typo, a doubled word). Navigation instructions carry spatial
hints derived from the expert's path and the scene (:mod:`amslam_sim.language.spatial_hints`): "Turn
around and walk to the fridge on your left", "Go straight to the counter by the window".

Some synonyms and phrasings are *unseen-only*: they appear only in valid_unseen and test_unseen
(:data:`UNSEEN_ONLY_PHRASES`). Instruction ``i`` describes subgoal ``i``.

    goal, instructions = annotate(split, task, demo, scene, rng)
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from amslam_common.objects import kind
from amslam_sim.benchmark.goals import slice_type
from amslam_sim.benchmark.registry import SubgoalSpec, TaskSpec
from amslam_sim.expert.demonstrations import Demonstration, Recorded
from amslam_sim.language.lexicon import (
    INSIDE_TYPES,
    UNSEEN_ONLY_NAMES,
    article,
    colour_word,
    is_unseen,
    pick_name,
    plural,
    preposition,
)
from amslam_sim.language.spatial_hints import bearing, landmark, neighbour, route, run_length_words
from amslam_sim.world.scene import Pose, Scene, SceneObject

Bank = Sequence[tuple[str, bool]]  # (template, unseen_only)

# ---------------------------------------------------------------------------------------------
# Phrase banks. Placeholders: {T} target, {C} container, {R} receptacle, {O} object, {K} knife,
# {L} lamp, {A} appliance, {P} parent, {M} movable receptacle, {a_*} with article, {prep}.

TURN: dict[str, Bank] = {
    'left': (('turn left', False), ('turn to the left', False), ('go left', False),
             ('make a left', False), ('hang a left', False), ('swivel left', True),
             ('pivot to the left', True)),
    'right': (('turn right', False), ('turn to the right', False), ('go right', False),
              ('make a right', False), ('hang a right', False), ('swivel right', True),
              ('pivot to the right', True)),
    'around': (('turn around', False), ('turn to face the other way', False),
               ('spin around', False), ('do an about-face', True)),
}
WALK: dict[str, Bank] = {
    'short': (('take a step forward', False), ('move forward a little', False),
              ('step forward', False), ('shuffle forward', True)),
    'few': (('walk forward a few steps', False), ('take a few steps', False),
            ('go forward a bit', False), ('take a couple of steps', False),
            ('advance a few paces', True)),
    'medium': (('walk forward', False), ('go straight', False), ('walk straight ahead', False),
               ('head forward', False), ('walk ahead', False), ('proceed straight', True)),
    'long': (('walk across the room', False), ('go straight across the room', False),
             ('walk to the other side of the room', False), ('walk all the way forward', False),
             ('traverse the room', True)),
}
ARRIVE: Bank = (
    (' to the {T}', False), (' to face the {T}', False), (' towards the {T}', False),
    (' until you reach the {T}', False), (' up to the {T}', False), (' and halt at the {T}', True),
)
SIDE: dict[str, Bank] = {
    'ahead': ((' in front of you', False), (' straight ahead', False), (' ahead of you', False)),
    'left': ((' on your left', False), (' to your left', False), (' on the left', False)),
    'right': ((' on your right', False), (' to your right', False), (' on the right', False)),
    'behind': ((' behind you', False), (' at your back', True)),
}
NEAR: Bank = ((' by the {X}', False), (' next to the {X}', False), (' near the {X}', False),
              (' beside the {X}', False), (' adjacent to the {X}', True))
GOTO_WITH_ROUTE: Bank = (
    ('{route}{arrive}{lm}.', False), ('{route}, then face the {T}{lm}.', False),
    ('{route}{arrive}{turned_side}.', False), ('{route}{arrive}.', False),
    ('{route}, then proceed to the {T}{lm}.', True),
)
GOTO_PLAIN: Bank = (
    ('Go to the {T}{side}.', False), ('Walk over to the {T}{lm}.', False),
    ('Head to the {T}{side}.', False), ('Go to the {T}{lm}.', False),
    ('Walk to the {T}.', False), ('Move to the {T}{lm}.', False),
    ('Make your way to the {T}{lm}.', True), ('Navigate to the {T}{side}.', True),
)
GOTO_TURN_ONLY: Bank = (
    ('{route} to face the {T}{lm}.', False), ('{route} and face the {T}.', False),
    ('Face the {T}{side}.', False), ('{route}, towards the {T}.', False),
    ('Swivel to face the {T}.', True),
)
GOTO_LOOK_ONLY: Bank = (
    ('Look {dir} at the {T}.', False), ('Look {dir} to see the {T}.', False),
    ('Glance {dir} at the {T}.', True),
)
PICKUP: Bank = (
    ('Pick up the {O}{from}{nb}.', False), ('Take the {O}{from}.', False),
    ('Grab the {O}{from}{nb}.', False), ('Get the {O}{from}.', False),
    ('Pick the {O} up{from}.', False), ('Take the {O}{nb}.', False),
    ('Fetch the {O}{from}.', True), ('Snatch the {O}{from}{nb}.', True),
    ('Lift the {O}{from}.', True),
)
PICKUP_OPEN: Bank = (
    ('Open the {C}, take out the {O} and close the {C}.', False),
    ('Open the {C} and remove the {O}, then close it.', False),
    ('Take the {O} out of the {C} and close the door.', False),
    ('Open the {C}, grab the {O}, close the {C} again.', False),
    ('Open the {C}, fetch the {O}, and shut the {C}.', True),
)
PUT: Bank = (
    ('Put the {O} {prep} the {R}{nb}.', False), ('Place the {O} {prep} the {R}.', False),
    ('Set the {O} down {prep} the {R}.', False), ('Put the {O} down {prep} the {R}{nb}.', False),
    ('Leave the {O} {prep} the {R}.', False), ('Place the {O} {prep} the {R}{nb}.', False),
    ('Deposit the {O} {prep} the {R}.', True), ('Stash the {O} {prep} the {R}.', True),
)
PUT_OPEN: Bank = (
    ('Open the {R}, put the {O} inside and close it.', False),
    ('Place the {O} in the {R} and close the door.', False),
    ('Open the {R}, place the {O} in it, then close the {R}.', False),
    ('Put the {O} in the {R} and close it.', False),
    ('Open the {R}, stash the {O} inside, then shut it.', True),
)
PUT_BIN: Bank = (
    ('Throw the {O} in the {R}.', False), ('Drop the {O} into the {R}.', False),
    ('Put the {O} in the {R}.', False), ('Toss the {O} into the {R}.', True),
)
HEAT: Bank = (
    ('Heat the {O} in the {A} and take it out again.', False),
    ('Put the {O} in the {A}, turn it on, then take the {O} back out.', False),
    ('Warm the {O} up in the {A}, then remove it.', False),
    ('Cook the {O} in the {A} and pick it back up.', False),
    ('Open the {A}, put the {O} inside, heat it, and take it out.', False),
    ('Nuke the {O} in the {A}, then retrieve it.', True),
    ('Zap the {O} in the {A} and retrieve it.', True),
)
COOL: Bank = (
    ('Chill the {O} in the {A} and take it out.', False),
    ('Put the {O} in the {A}, close the door, then open it and take the {O} out.', False),
    ('Cool the {O} in the {A}, then remove it.', False),
    ('Place the {O} in the {A} to cool it, then pick it back up.', False),
    ('Open the {A}, put the {O} in, close it, then take the {O} back out.', False),
    ('Refrigerate the {O} briefly, then retrieve it.', True),
)
CLEAN: Bank = (
    ('Rinse the {O} in the {A} and pick it back up.', False),
    ('Wash the {O} in the {A}, then take it out.', False),
    ('Put the {O} in the {A}, turn the water on and off, and pick it up.', False),
    ('Clean the {O} under the faucet and take it.', False),
    ('Rinse off the {O} in the {A}, then grab it.', False),
    ('Scrub the {O} in the {A} and retrieve it.', True),
    ('Douse the {O} with water in the {A}, then lift it out.', True),
)
SLICE: Bank = (
    ('Slice the {O}{on}.', False), ('Cut the {O}{on} with the {K}.', False),
    ('Use the {K} to slice the {O}.', False), ('Cut up the {O}{on}.', False),
    ('Slice the {O} into pieces.', False), ('Chop the {O}{on}.', True),
    ('Dice the {O} with the {K}.', True), ('Carve the {O}.', True),
)
SLICE_OPEN: Bank = (
    ('Open the {C}, slice the {O} and close the {C}.', False),
    ('Open the {C}, cut the {O} inside, then close it.', False),
    ('Open the {C}, chop the {O}, then shut it.', True),
)
TOGGLE: Bank = (
    ('Turn on the {L}.', False), ('Switch on the {L}.', False), ('Turn the {L} on.', False),
    ('Switch the {L} on.', False), ('Click the {L} on.', False),
    ('Flick on the {L}.', True), ('Illuminate the {L}.', True),
)
GOALS: dict[str, Bank] = {
    'pick_and_place_simple': (
        ('Put {a_O} {prep} the {P}.', False), ('Place {a_O} {prep} the {P}.', False),
        ('Move {a_O} to the {P}.', False), ('Take {a_O} and put it {prep} the {P}.', False),
        ('Put the {O} {prep} the {P}.', False), ('Relocate {a_O} to the {P}.', True),
        ('Your task is to put {a_O} {prep} the {P}.', True),
    ),
    'pick_two_obj_and_place': (
        ('Put two {Os} {prep} the {P}.', False), ('Place both {Os} {prep} the {P}.', False),
        ('Move two {Os} to the {P}.', False), ('Put a pair of {Os} {prep} the {P}.', False),
        ('Place two {Os} {prep} the {P}.', False),
        ('Your task is to relocate two {Os} to the {P}.', True),
        ('Deposit two {Os} {prep} the {P}.', True),
    ),
    'look_at_obj_in_light': (
        ('Examine {a_O} under the {L}.', False), ('Look at {a_O} by the light of the {L}.', False),
        ('Turn on the {L} while holding {a_O}.', False),
        ('Pick up {a_O} and turn on the {L}.', False),
        ('Hold {a_O} and switch on the {L}.', False), ('Inspect {a_O} with the {L} on.', False),
        ('Scrutinize {a_O} beneath the {L}.', True), ('Illuminate {a_O} using the {L}.', True),
    ),
    'pick_clean_then_place_in_recep': (
        ('Put a clean {O} {prep} the {P}.', False), ('Rinse {a_O} and put it {prep} the {P}.',
                                                     False),
        ('Wash {a_O}, then place it {prep} the {P}.', False),
        ('Place a washed {O} {prep} the {P}.', False),
        ('Clean {a_O} and set it {prep} the {P}.', False),
        ('Scrub {a_O} and deposit it {prep} the {P}.', True),
    ),
    'pick_heat_then_place_in_recep': (
        ('Put a heated {O} {prep} the {P}.', False), ('Heat {a_O} and put it {prep} the {P}.',
                                                      False),
        ('Place a warm {O} {prep} the {P}.', False),
        ('Microwave {a_O}, then put it {prep} the {P}.', False),
        ('Cook {a_O} in the microwave and place it {prep} the {P}.', False),
        ('Nuke {a_O} and deposit it {prep} the {P}.', True),
    ),
    'pick_cool_then_place_in_recep': (
        ('Put a chilled {O} {prep} the {P}.', False), ('Cool {a_O} and place it {prep} the {P}.',
                                                       False),
        ('Place a cold {O} {prep} the {P}.', False),
        ('Chill {a_O} in the fridge, then put it {prep} the {P}.', False),
        ('Put a cooled {O} {prep} the {P}.', False),
        ('Refrigerate {a_O} and deposit it {prep} the {P}.', True),
    ),
    'pick_and_place_with_movable_recep': (
        ('Put {a_M} with {a_O} in it {prep} the {P}.', False),
        ('Place {a_O} in {a_M} and put it {prep} the {P}.', False),
        ('Move {a_O} in {a_M} to the {P}.', False),
        ('Put {a_O} in {a_M}, then put the {M} {prep} the {P}.', False),
        ('Relocate {a_M} containing {a_O} to the {P}.', True),
    ),
}
SLICED_GOAL_PREFIX: Bank = (
    ('Slice {a_B}, then ', False), ('Cut {a_B} and ', False), ('', False), ('', False),
    ('Chop {a_B}, then ', True),
)
UNSEEN_ONLY_TEMPLATE_PHRASES: tuple[str, ...] = (
    'swivel', 'pivot', 'about-face', 'shuffle', 'advance', 'paces', 'proceed', 'traverse',
    'halt', 'at your back', 'adjacent to', 'make your way', 'navigate', 'glance', 'fetch',
    'snatch', 'lift', 'shut', 'deposit', 'stash', 'toss', 'nuke', 'zap', 'retrieve',
    'refrigerate', 'briefly', 'douse', 'chop', 'dice', 'carve', 'flick', 'illuminate',
    'scrutinize', 'beneath', 'relocate', 'your task is', 'containing',
)
UNSEEN_ONLY_PHRASES: tuple[str, ...] = tuple(sorted(set(UNSEEN_ONLY_NAMES)
                                                    | set(UNSEEN_ONLY_TEMPLATE_PHRASES)))

# Room words a name may carry only in its own room ('kitchen sink' is not said in a bathroom).
ROOM_NAME_WORDS: tuple[str, ...] = ('kitchen', 'bathroom')

NOISE_P = 0.12
OPTIONAL_DETAIL_P = 0.55
UNSEEN_WEIGHT = 0.5


# ---------------------------------------------------------------------------------------------


@dataclass
class Speaker:
    """One annotator: a random stream, the split's vocabulary, names chosen for the task."""

    rng: np.random.Generator
    unseen: bool
    chosen: dict[str, str]
    room_type: str = ''

    def choose(self, bank: Bank) -> str:
        options = [t for t, only in bank if self.unseen or not only]
        w = np.array([UNSEEN_WEIGHT if only else 1.0 for t, only in bank
                      if self.unseen or not only])
        return options[int(self.rng.choice(len(options), p=w / w.sum()))]

    def name(self, object_type: str, colour: bool = False) -> str:
        """The task's name for a type (kept 3 times in 4), sometimes with its colour."""
        if not object_type:
            return 'object'
        if object_type not in self.chosen:
            self.chosen[object_type] = self._fresh(object_type)
            name = self.chosen[object_type]
        elif self.rng.random() < 0.25:
            name = self._fresh(object_type)
        else:
            name = self.chosen[object_type]
        small = not kind(object_type).is_large if _known(object_type) else False
        if colour and small and self.rng.random() < 0.2 and ' of ' not in name:
            name = f'{colour_word(object_type)} {name}'
        return name

    def _fresh(self, object_type: str) -> str:
        name = ''
        for _ in range(8):
            name = pick_name(object_type, self.rng, self.unseen)
            if all(w == self.room_type or w not in name for w in ROOM_NAME_WORDS):
                return name
        return name

    def maybe(self, p: float = OPTIONAL_DETAIL_P) -> bool:
        return bool(self.rng.random() < p)


def _known(object_type: str) -> bool:
    try:
        kind(object_type)
    except KeyError:
        return False
    return True


def _fill(template: str, **values: str) -> str:
    return template.format(**values)


def _sentence(text: str) -> str:
    text = re.sub(r'\s+', ' ', text).strip()
    text = re.sub(r'\s+([,.])', r'\1', text)
    return text[:1].upper() + text[1:]


def add_noise(text: str, rng: np.random.Generator) -> str:
    """Annotator slips, now and then: lower case, no period, a swapped letter, a doubled word."""
    if rng.random() >= NOISE_P:
        return text
    kind_ = int(rng.integers(5))
    if kind_ == 0:
        return text[:1].lower() + text[1:]
    if kind_ == 1:
        return text.rstrip('.')
    if kind_ == 2:
        words = text.split(' ')
        long_ = [k for k, w in enumerate(words) if len(w) >= 6 and w.isalpha()]
        if long_:
            k = long_[int(rng.integers(len(long_)))]
            w = words[k]
            p = int(rng.integers(1, len(w) - 2))
            words[k] = w[:p] + w[p + 1] + w[p] + w[p + 2:]
        return ' '.join(words)
    if kind_ == 3:
        return text.replace(' the ', ' the the ', 1)
    return text.replace(', then ', ' then ', 1).lower()


# ---------------------------------------------------------------------------------------------
# Subgoal context from the demonstration


@dataclass
class SubgoalContext:
    spec: SubgoalSpec
    actions: list[str]
    start_pose: Pose | None
    records: list[Recorded]

    def main(self, action: str) -> Recorded | None:
        return next((r for r in self.records if r.action == action), None)


def contexts(demo: Demonstration) -> list[SubgoalContext]:
    out = [SubgoalContext(sg, [], None, []) for sg in demo.subgoals]
    for act, rec in zip(demo.actions, demo.records, strict=True):
        c = out[act.subgoal_index]
        if c.start_pose is None:
            c.start_pose = rec.pose
        c.actions.append(act.action)
        c.records.append(rec)
    return out


def _obj(scene: Scene, object_id: str) -> SceneObject | None:
    """An object of the start scene; a piece that did not exist yet stands for its whole."""
    if not object_id:
        return None
    if object_id not in scene.objects and '|' in object_id:
        object_id = object_id.rsplit('|', 1)[0]
    return scene.objects.get(object_id)


# ---------------------------------------------------------------------------------------------
# Instructions


def _route_phrase(sp: Speaker, steps: list[tuple[str, object]]) -> str:
    parts = []
    for what, value in steps[:4]:
        if what == 'turn':
            parts.append(sp.choose(TURN[str(value)]))
        else:
            parts.append(sp.choose(WALK[run_length_words(int(value))]))  # type: ignore[call-overload]
    if len(steps) > 4:
        parts.append('keep going')
    if len(parts) == 1:
        return parts[0]
    joiner = ', then ' if sp.maybe(0.5) else ' and '
    return ', '.join(parts[:-1]) + joiner + parts[-1]


def _near(sp: Speaker, scene: Scene, place: SceneObject | None, avoid: Sequence[str]) -> str:
    if place is None or not sp.maybe():
        return ''
    lm = landmark(scene, place, avoid)
    if lm is None:
        return ''
    return sp.choose(NEAR).replace('{X}', sp.name(lm.object_type))


def goto_instruction(sp: Speaker, scene: Scene, ctx: SubgoalContext) -> str:
    spec = ctx.spec
    lead = _obj(scene, spec.object_ids[0]) if spec.object_ids else None
    place = lead
    if lead is not None and spec.container and lead.parent and not lead.kind.is_large:
        place = scene.objects.get(lead.parent, lead)
    target = _goto_target(sp, spec, lead)
    lm = _near(sp, scene, place, (spec.target, spec.container))
    steps = route(ctx.actions)
    walks = [s for s in steps if s[0] == 'walk']
    side = turned_side = ''
    if place is not None and ctx.start_pose is not None and sp.maybe(0.5):
        c = place.bbox.centre
        side = sp.choose(SIDE[bearing(ctx.start_pose, c[0], c[1])])
        turned_side = sp.choose(SIDE[bearing(_after_first_turn(ctx.start_pose, steps), c[0],
                                             c[1])])
    values = {'T': target, 'lm': lm, 'side': side, 'turned_side': turned_side}
    if not steps:
        looks = [a for a in ctx.actions if a in ('LookUp', 'LookDown')]
        direction = 'down' if looks and looks[0] == 'LookDown' else 'up'
        text = _fill(sp.choose(GOTO_LOOK_ONLY), dir=direction, **values)
    elif not walks:
        text = _fill(sp.choose(GOTO_TURN_ONLY), route=_route_phrase(sp, steps), **values)
    elif sp.maybe(0.7):
        arrive = sp.choose(ARRIVE).replace('{T}', target)
        route_text = _route_phrase(sp, steps)
        template = sp.choose(GOTO_WITH_ROUTE)
        if 'then' in route_text:
            template = template.replace(', then ', ' and ')
        text = _fill(template, route=route_text, arrive=arrive, **values)
    else:
        text = _fill(sp.choose(GOTO_PLAIN), **values)
    return _sentence(text)


def _after_first_turn(pose: Pose, steps: list[tuple[str, object]]) -> Pose:
    """The pose once the route's opening turn is done (the frame "on your left" refers to)."""
    if not steps or steps[0][0] != 'turn':
        return pose
    delta = {'left': -90, 'right': 90, 'around': 180}[str(steps[0][1])]
    return Pose(pose.i, pose.j, (pose.rotation_deg + delta) % 360, pose.horizon_deg)


def _goto_target(sp: Speaker, spec: SubgoalSpec, lead: SceneObject | None) -> str:
    if not spec.container:
        return sp.name(spec.target)
    hidden = lead is not None and lead.kind.openable and lead.object_type == spec.container
    if hidden or sp.maybe(0.55):
        return sp.name(spec.container)
    t = sp.name(spec.target, colour=True)
    if sp.maybe(0.6):
        return f'{t} {preposition(spec.container, sp.rng)} the {sp.name(spec.container)}'
    return t


FROM_INSIDE: Bank = ((' from the {C}', False), (' in the {C}', False), (' out of the {C}', False),
                    (' that is in the {C}', False))
FROM_ON: Bank = ((' from the {C}', False), (' on the {C}', False), (' off the {C}', False),
                 (' that is on the {C}', False), (' sitting on the {C}', False))


def _from_phrase(sp: Speaker, container: str) -> str:
    if not container or not sp.maybe():
        return ''
    bank = FROM_INSIDE if container in INSIDE_TYPES else FROM_ON
    return sp.choose(bank).replace('{C}', sp.name(container))


def _neighbour_phrase(sp: Speaker, scene: Scene, target: SceneObject | None, rec: Recorded | None,
                      parent: str | None = None, at: tuple[float, float, float] | None = None,
                      ) -> str:
    if target is None or rec is None or not sp.maybe(0.45):
        return ''
    found = neighbour(scene, target, rec.pose, at=at, parent=parent)
    if found is None:
        return ''
    relation, other = found
    words = {'left of': 'to the left of', 'right of': 'to the right of', 'behind': 'behind',
             'in front of': 'in front of'}[relation]
    return f' {words} the {sp.name(other.object_type)}'


def interaction_instruction(sp: Speaker, scene: Scene, ctx: SubgoalContext) -> str:
    spec, t = ctx.spec, ctx.spec.type
    ids = spec.object_ids
    if t == 'PickupObject':
        rec = ctx.main('PickupObject')
        obj = sp.name(spec.target, colour=True)
        opened = ctx.main('OpenObject')
        if opened is not None:
            return _sentence(_fill(sp.choose(PICKUP_OPEN), O=obj, C=sp.name(opened.object_type)))
        target = _obj(scene, ids[0]) if ids else None
        return _sentence(_fill(sp.choose(PICKUP), O=obj, **{
            'from': _from_phrase(sp, spec.container),
            'nb': _neighbour_phrase(sp, scene, target, rec)}))
    if t == 'PutObject':
        rec = ctx.main('PutObject')
        obj, recep = sp.name(spec.target), sp.name(spec.receptacle)
        if spec.receptacle == 'GarbageCan':
            return _sentence(_fill(sp.choose(PUT_BIN), O=obj, R=recep))
        if _known(spec.receptacle) and kind(spec.receptacle).openable:
            return _sentence(_fill(sp.choose(PUT_OPEN), O=obj, R=recep))
        moved = _obj(scene, ids[0]) if ids else None
        nb = _neighbour_phrase(sp, scene, moved, rec, parent=ids[1] if len(ids) > 1 else None,
                               at=rec.at if rec is not None else None)
        return _sentence(_fill(sp.choose(PUT), O=obj, R=recep, nb=nb,
                               prep=preposition(spec.receptacle, sp.rng)))
    if t in ('HeatObject', 'CoolObject', 'CleanObject'):
        bank = {'HeatObject': HEAT, 'CoolObject': COOL, 'CleanObject': CLEAN}[t]
        return _sentence(_fill(sp.choose(bank), O=sp.name(spec.target),
                               A=sp.name(spec.receptacle)))
    if t == 'SliceObject':
        knife = _obj(scene, ids[1]) if len(ids) > 1 else None
        k = sp.name(knife.object_type) if knife is not None else 'knife'
        obj = sp.name(spec.target, colour=True)
        opened = ctx.main('OpenObject')
        if opened is not None:
            return _sentence(_fill(sp.choose(SLICE_OPEN), O=obj, C=sp.name(opened.object_type)))
        on = ''
        if spec.container and sp.maybe(0.4):
            on = f' {preposition(spec.container, sp.rng)} the {sp.name(spec.container)}'
        return _sentence(_fill(sp.choose(SLICE), O=obj, K=k, on=on))
    if t == 'ToggleObject':
        return _sentence(_fill(sp.choose(TOGGLE), L=sp.name(spec.target)))
    raise ValueError(f'no instruction template for subgoal type {t!r}')


def goal_text(sp: Speaker, task: TaskSpec) -> str:
    p = task.pddl
    base = p.object_target
    obj_type = slice_type(base) if p.object_sliced else base
    o = sp.name(obj_type, colour=not p.object_sliced)
    values = {
        'O': o, 'a_O': f'{article(o)} {o}', 'Os': plural(o), 'P': sp.name(p.parent_target),
        'L': sp.name(p.toggle_target) if p.toggle_target else 'lamp',
        'M': sp.name(p.mrecep_target) if p.mrecep_target else '',
        'prep': preposition(p.parent_target, sp.rng) if p.parent_target else 'on',
    }
    values['a_M'] = f'{article(values["M"])} {values["M"]}' if values['M'] else ''
    text = _fill(sp.choose(GOALS[task.task_type]), **values)
    if p.object_sliced:
        b = sp.name(base)
        prefix = sp.choose(SLICED_GOAL_PREFIX).replace('{a_B}', f'{article(b)} {b}')
        if prefix:
            text = prefix + text[:1].lower() + text[1:]
    return _sentence(text)


def annotate(split: str, task: TaskSpec, demo: Demonstration, scene: Scene,
             rng: np.random.Generator) -> tuple[str, list[str]]:
    """(goal, one instruction per subgoal) for a task solved by ``demo`` from the start
    ``scene``, with the vocabulary of ``split``."""
    sp = Speaker(rng, is_unseen(split), {}, scene.room_type)
    goal = add_noise(goal_text(sp, task), rng)
    out = []
    for ctx in contexts(demo):
        if ctx.spec.type == 'GotoLocation':
            text = goto_instruction(sp, scene, ctx)
        else:
            text = interaction_instruction(sp, scene, ctx)
        out.append(add_noise(text, rng))
    return goal, out


def contains_phrase(text: str, phrase: str) -> bool:
    """Whole-word, case-insensitive occurrence of a phrase."""
    return re.search(rf'(?<![\w-]){re.escape(phrase)}(?![\w-])', text, flags=re.IGNORECASE) \
        is not None


def unseen_only_phrases_in(text: str) -> list[str]:
    return [p for p in UNSEEN_ONLY_PHRASES if contains_phrase(text, p)]
