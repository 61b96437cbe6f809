"""The joint search: the most probable consistent readings of one task.

A reading is a template of the task's length with a type for every variable
(:mod:`.templates`). Its score is a weighted sum of features (:class:`Weights`):

- ``prior``: log p(template | task type, sliced), counted on alfred_train;
- ``task``: the goal-text model's log p(task type) + log p(sliced);
- ``steps``: the subgoal parser's sum over instructions of log p(the template's subgoal type);
- ``targets``: the target parser's sum over the template's navigations of
  log p(target, container) of the reading;
- ``goal``: the goal-text model's sum over roles (object, parent, movable receptacle, lamp) of
  log p(the reading's type, or None where the template has no such role);
- ``violations``: minus the number of soft constraints broken (a start location or another
  receptacle that ALFRED's table says does not take the object; :mod:`.constraints`).

Hard constraints (:class:`.constraints.Constraints`) remove readings. The search enumerates the
types of the shared roles (the object, the parent, ...) over a few candidates each, the ones the
parsers' readings and the goal model rank highest; for each, the other variables (another
receptacle, where an object stood) are chosen exactly, each group of variables that share a
navigation step by itself. It returns the best readings over all templates, best first.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

from ..parsers.labels import NAVIGATION, NO_CONTAINER
from .constraints import Constraints
from .evidence import InstructionEvidence
from .goal_model import ROLE_HEADS, SLICED, TASK_TYPE
from .templates import (
    LOC,
    NONE,
    OTHER,
    SHARED_ROLES,
    VAR,
    Assignment,
    Template,
    TemplateBank,
    Term,
    label_term,
    resolve_term,
    var_type,
)

FEATURES: tuple[str, ...] = ('prior', 'task', 'steps', 'targets', 'goal', 'violations')
GoalLogp = Mapping[str, Mapping[str, float]]  # head -> class -> log p
FLOOR = -30.0  # log-probability of something a model gives no number for
MAX_COMPONENT = 400  # most completions tried for one group of free variables


@dataclass(frozen=True)
class Weights:
    """Weights of the features (see the module docstring)."""

    prior: float = 1.0
    task: float = 1.0
    steps: float = 1.0
    targets: float = 1.0
    goal: float = 1.0
    violations: float = 3.0

    def vector(self) -> tuple[float, ...]:
        return tuple(getattr(self, name) for name in FEATURES)

    def score(self, features: Sequence[float]) -> float:
        return sum(w * f for w, f in zip(self.vector(), features, strict=True))

    def to_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class SearchSettings:
    """How wide the search is: candidates per shared role and readings kept."""

    role_width: int = 5
    free_width: int = 6
    keep: int = 10


@dataclass(frozen=True)
class Reading:
    """One consistent reading of a task: a template, its types, its features and score."""

    template: Template
    assignment: Assignment
    features: tuple[float, ...]
    score: float


_Completion = tuple[float, tuple[float, float], dict[tuple[str, int], str]]


@dataclass
class _Factor:
    """A navigation's target-parser term: its step and the free variables it involves."""

    step: int
    free: tuple[tuple[str, int], ...]


def _free_of(template: Template, term: Term) -> tuple[str, int] | None:
    if term.kind == LOC:
        return (LOC, term.var)
    if term.kind == VAR and template.roles[term.var] == OTHER:
        return (OTHER, term.var)
    return None


def _assignment(roles: Mapping[str, str], free: Mapping[tuple[str, int], str]) -> Assignment:
    return Assignment(dict(roles), {v: t for (k, v), t in free.items() if k == OTHER},
                      {v: t for (k, v), t in free.items() if k == LOC})


@dataclass
class TaskSearch:
    """The search over one task's readings (see the module docstring).

    ``evidence``: one :class:`InstructionEvidence` per instruction; ``goal``: the goal model's
    log-probabilities (head -> class -> log p).
    """

    evidence: Sequence[InstructionEvidence]
    goal: GoalLogp
    bank: TemplateBank
    constraints: Constraints
    weights: Weights = field(default_factory=Weights)
    settings: SearchSettings = field(default_factory=SearchSettings)

    def readings(self) -> list[Reading]:
        """The best readings over every template of the task's length, best first."""
        out: list[Reading] = []
        for template in self.bank.of_length(len(self.evidence)):
            out += self.template_readings(template)
        out.sort(key=lambda r: -r.score)
        return out[:self.settings.keep]

    # -- per template ---------------------------------------------------------------------------
    def template_readings(self, template: Template) -> list[Reading]:
        """The best ``keep`` readings of one template, best first."""
        fixed = self._fixed_features(template)
        factors = [_Factor(i, tuple(f for f in (_free_of(template, template.steps[i].target),
                                                _free_of(template, template.steps[i].container))
                                    if f is not None))
                   for i in template.navigations]
        free_vars = self._free_vars(template)
        groups = _components(free_vars, [f.free for f in factors])
        relevant = [_group_roles(template, group) for group in groups]
        domains = {v: self._free_domain(template, v) for v in free_vars}
        cache: dict[tuple[Any, ...], list[_Completion]] = {}
        weights = self.weights.vector()
        scored: list[tuple[float, tuple[float, ...], dict[str, str],
                           dict[tuple[str, int], str]]] = []
        for roles in self._role_assignments(template):
            base = self._role_features(template, roles, factors)
            if base is None:
                continue
            best: list[list[_Completion]] = []
            for k, group in enumerate(groups):
                key = (k, *(roles.get(r, '') for r in relevant[k]))
                if key not in cache:
                    cache[key] = self._complete(template, roles, group, domains, factors)
                best.append(cache[key])
            if any(not options for options in best):
                continue
            for features, free in _combine(fixed, base, best):
                score = sum(w * f for w, f in zip(weights, features, strict=True))
                scored.append((score, features, roles, free))
        scored.sort(key=lambda row: -row[0])
        return [Reading(template, _assignment(roles, free), features, score)
                for score, features, roles, free in scored[:self.settings.keep]]

    def _fixed_features(self, template: Template) -> tuple[float, float, float]:
        """prior, task and steps: the same for every assignment of a template."""
        goal = self.goal
        task = (goal[TASK_TYPE].get(template.task_type, FLOOR)
                + goal[SLICED].get(str(template.sliced), FLOOR))
        steps = sum(ev.type_logp(s.action) for ev, s in zip(self.evidence, template.steps,
                                                             strict=True))
        return self.bank.log_prior(template), task, steps

    # -- shared roles ---------------------------------------------------------------------------
    def _role_actions(self, template: Template, role: str) -> list[tuple[str, bool]]:
        """(action, sliced) of every interaction that acts on a variable of ``role``."""
        out = []
        for step in template.steps:
            if step.action == NAVIGATION:
                continue
            term = step.target
            if term.kind == VAR and template.roles[term.var] == role:
                out.append((step.action, term.sliced))
        return out

    def _role_candidates(self, template: Template, role: str) -> list[str]:
        names: dict[str, float] = defaultdict(float)
        heard: set[str] = set()
        steps = [i for i in template.navigations
                 if template.steps[i].target.kind == VAR
                 and template.roles[template.steps[i].target.var] == role]
        for i in steps:
            for name, _ in self._targets_at(template, i, self.settings.role_width + 3):
                heard.add(name)
        head = role if role in ROLE_HEADS else ''
        if head:
            ranked = sorted(self.goal[head].items(), key=lambda kv: -kv[1])
            heard.update(n for n, _ in ranked[:4] if n != NO_CONTAINER)
        actions = self._role_actions(template, role)
        for name in heard:
            if not self.constraints.role_allows(role, name, actions):
                continue
            names[name] = sum(self._best_target_logp(template, i, name) for i in steps)
            if head:
                names[name] += self.goal[head].get(name, FLOOR)
        ranked_names = sorted(names, key=lambda n: (-names[n], n))
        return ranked_names[:self.settings.role_width]

    def _targets_at(self, template: Template, i: int, count: int) -> list[tuple[str, float]]:
        container = template.steps[i].container
        ev = self.evidence[i]
        return ev.best_targets(count, NO_CONTAINER if container.kind == NONE else None)

    def _best_target_logp(self, template: Template, i: int, name: str) -> float:
        container = template.steps[i].container
        ev = self.evidence[i]
        if container.kind == NONE:
            return max(ev.pair_logp(name, NO_CONTAINER), FLOOR)
        return max(ev.target_logp_best(name), FLOOR)

    def _role_assignments(self, template: Template) -> Iterable[dict[str, str]]:
        present = [r for r in SHARED_ROLES if r in template.roles]
        options = [self._role_candidates(template, r) for r in present]
        for combo in itertools.product(*options):
            yield dict(zip(present, combo, strict=True))

    def _role_features(self, template: Template, roles: Mapping[str, str],
                       factors: Sequence[_Factor]) -> tuple[float, float, float] | None:
        """(targets of the factors without free variables, violations, goal), None when a hard
        constraint is broken."""
        assignment = Assignment(dict(roles))
        violations = 0.0
        for step in template.steps:
            if step.action != 'PutObject' or _free_of(template, step.receptacle) or _free_of(
                    template, step.target):
                continue
            receptacle = resolve_term(template, assignment, step.receptacle)
            held = resolve_term(template, assignment, step.target)
            accepted = self.constraints.accepts(receptacle, held)
            if accepted is False:
                if template.roles[step.receptacle.var] in ('parent', 'mrecep'):
                    return None
                violations -= 1.0
        targets = 0.0
        for f in factors:
            if not f.free:
                targets += self._factor_logp(template, assignment, f.step)
        goal = 0.0
        for head in ROLE_HEADS:
            goal += self.goal[head].get(roles.get(head, NO_CONTAINER), FLOOR)
        return targets, violations, goal

    def _factor_logp(self, template: Template, assignment: Assignment, i: int) -> float:
        step = template.steps[i]
        target = resolve_term(template, assignment, label_term(step.target))
        container = resolve_term(template, assignment, step.container)
        return max(self.evidence[i].pair_logp(target, container), FLOOR)

    # -- free variables -------------------------------------------------------------------------
    def _free_vars(self, template: Template) -> list[tuple[str, int]]:
        out = [(OTHER, v) for v, r in enumerate(template.roles) if r == OTHER]
        return out + [(LOC, v) for v in template.loc_vars()]

    def _free_domain(self, template: Template, var: tuple[str, int]) -> list[str]:
        kind, v = var
        width = self.settings.free_width
        names: dict[str, float] = {}
        for i in template.navigations:
            step = template.steps[i]
            if step.target.kind == VAR and step.target.var == v and kind == OTHER:
                for name, lp in self._targets_at(template, i, width):
                    names[name] = max(names.get(name, FLOOR), lp)
            if _free_of(template, step.container) == var:
                for name, lp in self.evidence[i].best_containers(width):
                    names[name] = max(names.get(name, FLOOR), lp)
        if kind == LOC:
            names.setdefault(NO_CONTAINER, FLOOR)
        ranked = sorted(names, key=lambda n: (-names[n], n))[:width]
        return ranked or self._where_the_agent_stands(template, v)

    def _where_the_agent_stands(self, template: Template, var: int) -> list[str]:
        """A receptacle no navigation names (the knife put down right after slicing, where the
        agent stands): the container the last navigation before its first use is most probably
        read to have (the only value: no evidence to choose by)."""
        first = next(i for i, s in enumerate(template.steps)
                     if var in (s.target.var, s.container.var, s.receptacle.var))
        before = [i for i in template.navigations if i < first]
        if not before:
            return ['']
        ranked = self.evidence[before[-1]].best_containers(self.settings.free_width + 1)
        return [n for n, _ in ranked if n != NO_CONTAINER][:1] or ['']

    def _complete(self, template: Template, roles: Mapping[str, str],
                  group: Sequence[tuple[str, int]], domains: Mapping[tuple[str, int], list[str]],
                  factors: Sequence[_Factor]) -> list[_Completion]:
        """The two best completions of a group of free variables: (weighted score,
        (targets, violations), the types)."""
        members = set(group)
        touching = [f for f in factors if members.intersection(f.free)]
        options = [domains[v] for v in group]
        while math.prod(len(o) for o in options) > MAX_COMPONENT:
            options = [o[:max(1, len(o) - 1)] for o in options]
        scored = []
        for combo in itertools.product(*options):
            chosen = dict(zip(group, combo, strict=True))
            assignment = _assignment(roles, chosen)
            targets = sum(self._factor_logp(template, assignment, f.step) for f in touching)
            violations = -float(self._soft_violations(template, assignment, members))
            score = self.weights.targets * targets + self.weights.violations * violations
            scored.append((score, (targets, violations), chosen))
        scored.sort(key=lambda s: -s[0])
        return scored[:2]

    def _soft_violations(self, template: Template, assignment: Assignment,
                         members: set[tuple[str, int]]) -> int:
        """Start locations, and puts into other receptacles, that the table rules out, among
        those involving a variable of ``members``."""
        count = 0
        for kind, v in members:
            if kind == LOC:
                where = assignment.locs.get(v, NO_CONTAINER)
                obj = var_type(template, assignment, v)
                if where != NO_CONTAINER and self.constraints.accepts(where, obj) is False:
                    count += 1
        for step in template.steps:
            if step.action != 'PutObject':
                continue
            touched = {_free_of(template, step.receptacle), _free_of(template, step.target)}
            if not members.intersection(touched):
                continue
            receptacle = resolve_term(template, assignment, step.receptacle)
            held = resolve_term(template, assignment, step.target)
            if self.constraints.accepts(receptacle, held) is False:
                count += 1
        return count


def _combine(fixed: tuple[float, float, float], base: tuple[float, float, float],
             best: Sequence[Sequence[_Completion]]
             ) -> list[tuple[tuple[float, ...], dict[tuple[str, int], str]]]:
    """Features and free types of the best completion, and of each group's second best with
    the other groups at their best."""
    picks = [[0] * len(best)]
    for g, options in enumerate(best):
        if len(options) > 1:
            picks.append([1 if k == g else 0 for k in range(len(best))])
    out: list[tuple[tuple[float, ...], dict[tuple[str, int], str]]] = []
    for pick in picks:
        free: dict[tuple[str, int], str] = {}
        targets, violations = base[0], base[1]
        for options, k in zip(best, pick, strict=True):
            _, (t, v), chosen = options[k]
            free.update(chosen)
            targets, violations = targets + t, violations + v
        out.append(((*fixed, targets, base[2], violations), free))
    return out


def _group_roles(template: Template, group: Sequence[tuple[str, int]]) -> tuple[str, ...]:
    """The shared roles whose types the completion of ``group`` depends on: those of the
    variables in the steps that involve a variable of the group (and of the objects whose start
    locations are in it)."""
    members = set(group)
    found: set[str] = set()

    def add(term: Term) -> None:
        if term.kind in (VAR, LOC) and template.roles[term.var] in SHARED_ROLES:
            found.add(template.roles[term.var])

    for kind, v in group:
        if kind == LOC and template.roles[v] in SHARED_ROLES:
            found.add(template.roles[v])
    for step in template.steps:
        terms = (step.target, step.container, step.receptacle)
        if members.intersection(_free_of(template, t) for t in terms):
            for t in terms:
                add(t)
    return tuple(sorted(found))


def _components(variables: Sequence[tuple[str, int]],
                links: Iterable[Sequence[tuple[str, int]]]) -> list[list[tuple[str, int]]]:
    """Groups of variables connected by sharing a factor (each group in a fixed order)."""
    parent = {v: v for v in variables}

    def root(v: tuple[str, int]) -> tuple[str, int]:
        while parent[v] != v:
            v = parent[v]
        return v

    for link in links:
        for a, b in itertools.pairwise(link):
            parent[root(a)] = root(b)
    groups: dict[tuple[str, int], list[tuple[str, int]]] = defaultdict(list)
    for v in variables:
        groups[root(v)].append(v)
    return [groups[k] for k in sorted(groups)]

