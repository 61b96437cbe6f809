"""Task templates: the structure of an ALFRED task, abstracted from the expert's plans.

A template is a plan whose objects are variables: every object instance the plan touches is one
variable, numbered in order of first appearance, and every subgoal says which variables it acts
on. The templates of ``alfred_train`` are counted once (:class:`TemplateBank`); a task reading is
one template with a type for every variable (:class:`Assignment`).

What a template fixes, for every subgoal (the labels of :mod:`..parsers.labels`):

- PickupObject / SliceObject of instance ``x``: target ``type(x)`` (``+Sliced`` for a slice of a
  sliced object), container *where x stands*: the receptacle of the latest earlier PutObject of
  ``x`` when the plan put it down before (the same receptacle where the plan returns), else
  ``loc(x)``, one variable per instance for where it stood at the start;
- PutObject: the held object into the receptacle ``type(r)``; Heat / Cool / CleanObject: the held
  object into the appliance (a constant type: Microwave, Fridge, SinkBasin);
- ToggleObject: target ``type(t)``;
- a GotoLocation: what the subgoal after it acts on, as the target parser's labels say: the
  object (and where it stands) of a Pickup / Slice / Toggle, the receptacle of a Put, the
  appliance of a Heat / Cool / Clean, with no container for the last three.

Every variable has a role (:data:`ROLES`), read from the task's PDDL parameters when a template is
made from a plan: the object of the task (all instances of it share one type: "two objects" are
two instances of the same type), the parent receptacle, the movable receptacle, the lamp, the
knife of a sliced task, an appliance, or another receptacle (where the knife is put down). A
reading gives one type per role (the same object carried through pick, heat and put) and one per
``other`` variable and per ``loc`` variable.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from amslam_common.alfred_ids import object_type

from ..parsers.labels import NAVIGATION, NO_CONTAINER

OBJECT, PARENT, MRECEP, LAMP, KNIFE, APPLIANCE, OTHER = (
    'object', 'parent', 'mrecep', 'lamp', 'knife', 'appliance', 'other')
ROLES: tuple[str, ...] = (OBJECT, PARENT, MRECEP, LAMP, KNIFE, APPLIANCE, OTHER)
SHARED_ROLES: tuple[str, ...] = (OBJECT, PARENT, MRECEP, LAMP, KNIFE)  # one type per role
GOAL_ROLES: tuple[str, ...] = (OBJECT, PARENT, MRECEP, LAMP)  # what the goal text names
KNIVES: frozenset[str] = frozenset({'Knife', 'ButterKnife'})
APPLIANCE_ACTIONS: frozenset[str] = frozenset({'HeatObject', 'CoolObject', 'CleanObject'})
SLICED_SUFFIX = 'Sliced'
VAR, LOC, NONE = 'var', 'loc', 'none'


class TemplateError(ValueError):
    """A plan that the template rules cannot express (its labels would not be reproduced)."""


@dataclass(frozen=True)
class Term:
    """A type in a template: ``var`` (the type of variable ``var``, of its slices when
    ``sliced``), ``loc`` (where variable ``var`` stood at the start) or ``none``."""

    kind: str = NONE
    var: int = -1
    sliced: bool = False

    def to_list(self) -> list[Any]:
        return [self.kind, self.var, int(self.sliced)]

    @classmethod
    def from_list(cls, row: Sequence[Any]) -> Term:
        return cls(str(row[0]), int(row[1]), bool(row[2]))


NO_TERM = Term()


@dataclass(frozen=True)
class Step:
    """One subgoal of a template (see the module docstring)."""

    action: str
    target: Term = NO_TERM
    container: Term = NO_TERM
    receptacle: Term = NO_TERM

    def to_list(self) -> list[Any]:
        return [self.action, self.target.to_list(), self.container.to_list(),
                self.receptacle.to_list()]

    @classmethod
    def from_list(cls, row: Sequence[Any]) -> Step:
        return cls(str(row[0]), *(Term.from_list(r) for r in row[1:4]))


@dataclass(frozen=True)
class Template:
    """A task type's plan over variables: ``roles[v]`` (and ``constants[v]``: a fixed type, for
    appliances, else '') per variable, one :class:`Step` per subgoal."""

    task_type: str
    sliced: bool
    roles: tuple[str, ...]
    constants: tuple[str, ...]
    steps: tuple[Step, ...]

    @property
    def actions(self) -> tuple[str, ...]:
        return tuple(s.action for s in self.steps)

    @property
    def navigations(self) -> tuple[int, ...]:
        return tuple(i for i, s in enumerate(self.steps) if s.action == NAVIGATION)

    def loc_vars(self) -> tuple[int, ...]:
        """Variables whose start location some step refers to."""
        found = {t.var for s in self.steps for t in (s.target, s.container, s.receptacle)
                 if t.kind == LOC}
        return tuple(sorted(found))

    def role_vars(self, role: str) -> tuple[int, ...]:
        return tuple(v for v, r in enumerate(self.roles) if r == role)

    def to_dict(self) -> dict[str, Any]:
        return {'task_type': self.task_type, 'sliced': self.sliced, 'roles': list(self.roles),
                'constants': list(self.constants),
                'steps': [s.to_list() for s in self.steps]}

    @classmethod
    def from_dict(cls, row: Mapping[str, Any]) -> Template:
        return cls(str(row['task_type']), bool(row['sliced']), tuple(row['roles']),
                   tuple(row['constants']), tuple(Step.from_list(s) for s in row['steps']))


@dataclass(frozen=True)
class Assignment:
    """Types for a template: one per shared role, one per other variable, one per ``loc``."""

    roles: Mapping[str, str] = field(default_factory=dict)
    others: Mapping[int, str] = field(default_factory=dict)
    locs: Mapping[int, str] = field(default_factory=dict)


@dataclass(frozen=True)
class ResolvedStep:
    """A template step with types: what a subgoal source hands the execution phase."""

    action: str
    target: str
    container: str
    receptacle: str


def var_type(template: Template, assignment: Assignment, var: int) -> str:
    role = template.roles[var]
    if role == APPLIANCE:
        return template.constants[var]
    if role == OTHER:
        return assignment.others.get(var, '')
    return assignment.roles.get(role, '')


def resolve_term(template: Template, assignment: Assignment, term: Term) -> str:
    """The type a term names under an assignment (``None`` for ``none``)."""
    if term.kind == NONE:
        return NO_CONTAINER
    if term.kind == LOC:
        return assignment.locs.get(term.var, NO_CONTAINER)
    name = var_type(template, assignment, term.var)
    return name + SLICED_SUFFIX if term.sliced and name else name


def resolve(template: Template, assignment: Assignment) -> list[ResolvedStep]:
    """Every step with its types."""
    return [ResolvedStep(s.action, resolve_term(template, assignment, s.target),
                         resolve_term(template, assignment, s.container),
                         resolve_term(template, assignment, s.receptacle))
            for s in template.steps]


def label_term(term: Term) -> Term:
    """The term as the target parser's labels name it: a slice by its whole object's type (the
    plan's ``coordinateObjectId``)."""
    return Term(term.kind, term.var) if term.sliced else term


def navigation_pairs(template: Template, assignment: Assignment) -> dict[int, tuple[str, str]]:
    """(target, container) of every GotoLocation step, as the target parser's labels name them
    (a slice by its whole object's type: ``Apple``, where the execution phase needs
    ``AppleSliced``)."""
    return {i: (resolve_term(template, assignment, label_term(template.steps[i].target)),
                resolve_term(template, assignment, template.steps[i].container))
            for i in template.navigations}


# ------------------------------------------------------------------ templates from plans


def _action(subgoal: Mapping[str, Any]) -> str:
    return subgoal['discrete_action']['action']


def _type_of(field_: Any) -> str:
    if isinstance(field_, list | tuple) and field_ and isinstance(field_[0], str):
        return field_[0]
    return ''


def split_instance(object_id: str) -> tuple[str, bool]:
    """(the whole object's id, whether ``object_id`` is one of its slices): slices are
    ``Type|x|y|z|TypeSliced_k``."""
    parts = object_id.split('|')
    if len(parts) > 4 and parts[4].startswith(parts[0] + SLICED_SUFFIX):
        return '|'.join(parts[:4]), True
    return object_id, False


def _base_type(object_id: str) -> str:
    return object_type(object_id)


class _PlanReader:
    """One pass over a plan: variables, steps, and the types the plan gives them."""

    def __init__(self, pddl: Mapping[str, Any]) -> None:
        self.pddl = pddl
        self.ids: dict[str, int] = {}
        self.types: list[str] = []
        self.picked: set[int] = set()
        self.put_into: set[int] = set()
        self.toggled: set[int] = set()
        self.sliced_with: set[int] = set()
        self.appliances: set[int] = set()
        self.last_put: dict[int, int] = {}
        self.held: Term = NO_TERM
        self.steps: list[Step | None] = []
        self.loc_types: dict[int, str] = {}

    def var(self, object_id: str, object_type: str = '') -> int:
        if object_id not in self.ids:
            self.ids[object_id] = len(self.types)
            self.types.append(object_type or _base_type(object_id))
        return self.ids[object_id]

    def where(self, var: int) -> Term:
        if var in self.last_put:
            return Term(VAR, self.last_put[var])
        return Term(LOC, var)

    def read(self, subgoal: Mapping[str, Any]) -> None:
        action, pa = _action(subgoal), subgoal['planner_action']
        if action == NAVIGATION:
            self.steps.append(None)  # filled from the next step
            return
        handler = {'PickupObject': self._pickup, 'PutObject': self._put,
                   'SliceObject': self._slice, 'ToggleObject': self._toggle}.get(action)
        if handler is not None:
            self.steps.append(handler(pa))
        elif action in APPLIANCE_ACTIONS:
            self.steps.append(self._appliance(action, pa))
        else:
            raise TemplateError(f'no template rule for {action}')

    def _pickup(self, pa: Mapping[str, Any]) -> Step:
        base, sliced = split_instance(str(pa['objectId']))
        v = self.var(base)
        self.picked.add(v)
        where = self.where(v)
        if where.kind == LOC and v not in self.loc_types:
            self.loc_types[v] = _type_of(pa.get('coordinateReceptacleObjectId')) or NO_CONTAINER
        self.held = Term(VAR, v, sliced)
        self.last_put.pop(v, None)
        return Step('PickupObject', Term(VAR, v, sliced), where)

    def _put(self, pa: Mapping[str, Any]) -> Step:
        if self.held.kind != VAR:
            raise TemplateError('PutObject with nothing held')
        r = self.var(str(pa['receptacleObjectId']))
        self.put_into.add(r)
        held, self.held = self.held, NO_TERM
        self.last_put[held.var] = r
        return Step('PutObject', held, NO_TERM, Term(VAR, r))

    def _appliance(self, action: str, pa: Mapping[str, Any]) -> Step:
        kind = _type_of(pa.get('coordinateReceptacleObjectId'))
        if not kind or self.held.kind != VAR:
            raise TemplateError(f'{action} without an appliance or a held object')
        a = self.var(f'<appliance {kind}>', kind)
        self.appliances.add(a)
        return Step(action, self.held, NO_TERM, Term(VAR, a))

    def _slice(self, pa: Mapping[str, Any]) -> Step:
        v = self.var(split_instance(str(pa['objectId']))[0])
        if self.held.kind == VAR:
            self.sliced_with.add(self.held.var)
        return Step('SliceObject', Term(VAR, v), self.where(v))

    def _toggle(self, pa: Mapping[str, Any]) -> Step:
        v = self.var(str(pa['objectId']))
        self.toggled.add(v)
        return Step('ToggleObject', Term(VAR, v))

    def role(self, v: int) -> str:
        kind, p = self.types[v], self.pddl
        if v in self.appliances:
            return APPLIANCE
        if v in self.toggled and kind == p.get('toggle_target'):
            return LAMP
        if v in self.sliced_with and kind in KNIVES and p.get('object_sliced'):
            return KNIFE
        if kind == p.get('object_target') and v not in self.put_into:
            return OBJECT
        if kind == p.get('mrecep_target'):
            return MRECEP
        if kind == p.get('parent_target') and v in self.put_into:
            return PARENT
        return OTHER


def _navigation_step(nxt: Step) -> Step:
    if nxt.action in ('PickupObject', 'SliceObject'):
        return Step(NAVIGATION, nxt.target, nxt.container)
    if nxt.action == 'ToggleObject':
        return Step(NAVIGATION, nxt.target)
    if nxt.action == 'PutObject' or nxt.action in APPLIANCE_ACTIONS:
        return Step(NAVIGATION, nxt.receptacle)
    raise TemplateError(f'no navigation rule before {nxt.action}')


def template_of(traj: Mapping[str, Any],
                labels_of: Mapping[int, tuple[str, str]] | None = None
                ) -> tuple[Template, Assignment]:
    """The template of a trajectory's plan and the types its plan gives.

    ``labels_of``: the target parser's labels (GotoLocation index -> (target, container)); with
    them, where an object stood at the start is taken from the labels (which follow the spatial
    rule when the plan names no receptacle) and the template is checked to reproduce every label
    (:class:`TemplateError` otherwise).
    """
    from ..parsers.labels import subgoals

    plan = subgoals(traj)
    reader = _PlanReader(traj['pddl_params'])
    for subgoal in plan:
        reader.read(subgoal)
    steps: list[Step] = []
    for i, step in enumerate(reader.steps):
        if step is None:
            nxt = reader.steps[i + 1] if i + 1 < len(reader.steps) else None
            if nxt is None:
                raise TemplateError(f'GotoLocation {i} is not followed by an interaction')
            step = _navigation_step(nxt)
        steps.append(step)
    roles = tuple(reader.role(v) for v in range(len(reader.types)))
    constants = tuple(reader.types[v] if r == APPLIANCE else '' for v, r in enumerate(roles))
    template = Template(str(traj['task_type']), bool(traj['pddl_params'].get('object_sliced')),
                        roles, constants, tuple(steps))
    locs = dict(reader.loc_types)
    for i, (_, container) in sorted((labels_of or {}).items(), reverse=True):
        term = steps[i].container
        if term.kind == LOC:
            locs[term.var] = container  # the first navigation to the object decides
    shared: dict[str, str] = {}
    others: dict[int, str] = {}
    for v, role in enumerate(roles):
        if role == OTHER:
            others[v] = reader.types[v]
        elif role != APPLIANCE and shared.setdefault(role, reader.types[v]) != reader.types[v]:
            raise TemplateError(f'two types for the {role}: {shared[role]}, {reader.types[v]}')
    assignment = Assignment(shared, others, locs)
    if labels_of is not None:
        got = navigation_pairs(template, assignment)
        for i, pair in labels_of.items():
            if got.get(i) != tuple(pair):
                raise TemplateError(f'GotoLocation {i}: the template gives {got.get(i)}, '
                                    f'the labels {tuple(pair)}')
    return template, assignment


# ------------------------------------------------------------------ the bank of templates


@dataclass
class TemplateBank:
    """How often each template occurs in the training plans (one count per trajectory).

    ``log_prior(t)``: log p(template | task type, sliced), add-``alpha`` smoothed over the
    templates of that task type.
    """

    counts: dict[Template, int] = field(default_factory=dict)
    alpha: float = 0.5

    @classmethod
    def build(cls, templates: Iterable[Template], alpha: float = 0.5) -> TemplateBank:
        return cls(dict(Counter(templates)), alpha)

    def of_length(self, n: int) -> list[Template]:
        """Templates of ``n`` subgoals, most frequent first."""
        found = [t for t in self.counts if len(t.steps) == n]
        return sorted(found, key=lambda t: (-self.counts[t], repr(t)))

    def log_prior(self, template: Template) -> float:
        same = [c for t, c in self.counts.items()
                if (t.task_type, t.sliced) == (template.task_type, template.sliced)]
        total = sum(same) + self.alpha * len(same)
        return math.log((self.counts.get(template, 0) + self.alpha) / total)

    def to_list(self) -> list[dict[str, Any]]:
        rows = sorted(self.counts.items(), key=lambda kv: (-kv[1], repr(kv[0])))
        return [{**t.to_dict(), 'count': c} for t, c in rows]

    @classmethod
    def from_list(cls, rows: Sequence[Mapping[str, Any]], alpha: float = 0.5) -> TemplateBank:
        return cls({Template.from_dict(r): int(r['count']) for r in rows}, alpha)
