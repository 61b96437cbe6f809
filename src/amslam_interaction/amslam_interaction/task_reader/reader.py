"""The task reader: one consistent reading of a whole task, the API its service calls.

    reader = load_task_reader()            # the shipped checkpoint and parsers
    reading = reader.read('Put a washed apple in the fridge.', [instruction, ...])
    reading.task_type, reading.subgoals    # ReadSubgoal(type, target, container, receptacle, ...)

From the goal text and every step-by-step instruction together it returns one set of subgoals,
their targets and containers (:mod:`.search`), with, for each navigation, the other (target,
container) pairs of the next most probable readings (``alternatives``), for the execution phase
to choose among by what its map and its observations show. Names are the execution phase's: a
slice is ``AppleSliced`` (the target parser's labels name it ``Apple``).

**Scene alternatives** (:class:`SceneAlternatives`, from the checkpoint): after those, each
navigation also lists the target parser's next targets for its instruction down to a floor
probability chosen on the tune floor plans (at most ``max_count`` in all). They are for the
execution phase to check against what it sees when the first reading is not to be had ("the
counter" of a room with no CounterTop, where a Desk stands in view), never to navigate by.

When no template has the task's number of instructions (or every reading breaks a hard
constraint), the reading is the per-instruction parsers' own (``fallback``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..parsers.inference import InstructionParser, ParseResult, check_instruction
from ..parsers.labels import NAVIGATION, NO_CONTAINER
from .constraints import Constraints
from .evidence import InstructionEvidence, task_evidence
from .goal_model import TASK_TYPE, GoalModel
from .search import GoalLogp, Reading, SearchSettings, TaskSearch, Weights
from .templates import NONE, SLICED_SUFFIX, Step, TemplateBank, navigation_pairs, resolve

MIN_ALTERNATIVE_PROBABILITY = 0.02
MAX_ALTERNATIVES = 4


@dataclass(frozen=True)
class SceneAlternatives:
    """The second tier of a navigation's alternatives: the target parser's targets of at least
    ``floor`` probability, until the navigation has ``max_count`` alternatives."""

    floor: float
    max_count: int = 8

    def __post_init__(self) -> None:
        if not 0.0 < self.floor < 1.0 or self.max_count < 1:
            raise ValueError('scene alternatives need 0 < floor < 1 and max_count >= 1')


@dataclass(frozen=True)
class ReadSubgoal:
    """One subgoal of a reading (container and receptacle '' for none)."""

    type: str
    target: str = ''
    container: str = ''
    receptacle: str = ''
    alternatives: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class TaskReading:
    """The reader's answer for one task.

    ``subgoals``: one per instruction. ``label_pairs``: (target, container) per navigation index
    as the target parser's labels name them (for evaluation). ``probability``: the best
    reading's share of the kept readings' exp(score). ``readings``: the kept readings, best
    first (empty for a fallback).
    """

    task_type: str
    task_type_probability: float
    subgoals: tuple[ReadSubgoal, ...]
    label_pairs: dict[int, tuple[str, str]]
    probability: float
    fallback: bool = False
    readings: tuple[Reading, ...] = field(default=(), repr=False)


def _container(name: str) -> str:
    return '' if name in ('', NO_CONTAINER) else name


def _posteriors(readings: Sequence[Reading]) -> list[float]:
    top = max(r.score for r in readings)
    weights = [math.exp(r.score - top) for r in readings]
    total = sum(weights)
    return [w / total for w in weights]


def reading_subgoals(readings: Sequence[Reading],
                     evidence: Sequence[InstructionEvidence] = (),
                     scene: SceneAlternatives | None = None) -> tuple[ReadSubgoal, ...]:
    """The best reading's subgoals, each navigation with its other readings, most probable
    first (at most MAX_ALTERNATIVES): the pairs the other kept readings give that step (their
    summed posterior at least MIN_ALTERNATIVE_PROBABILITY), then the target parser's own next
    pairs for its instruction (``evidence``; probability at least MIN_ALTERNATIVE_PROBABILITY);
    then, with ``scene``, its next targets (with the first reading's container) down to
    ``scene.floor``, up to ``scene.max_count`` alternatives in all."""
    posts = _posteriors(readings)
    resolved = [resolve(r.template, r.assignment) for r in readings]
    template = readings[0].template
    out = []
    for i, step in enumerate(resolved[0]):
        alternatives: list[tuple[str, str]] = []
        first = (step.target, _container(step.container))
        if step.action == NAVIGATION:
            mass: dict[tuple[str, str], float] = {}
            for steps, p in zip(resolved, posts, strict=True):
                pair = (steps[i].target, _container(steps[i].container))
                mass[pair] = mass.get(pair, 0.0) + p
            ranked = sorted((p for p in mass if p != first), key=lambda p: -mass[p])
            alternatives = [p for p in ranked if mass[p] >= MIN_ALTERNATIVE_PROBABILITY]
            if i < len(evidence):
                for pair in _parser_pairs(evidence[i], template.steps[i]):
                    if pair != first and pair not in alternatives:
                        alternatives.append(pair)
        alternatives = alternatives[:MAX_ALTERNATIVES]
        if scene is not None and step.action == NAVIGATION and i < len(evidence):
            for pair in _scene_pairs(evidence[i], template.steps[i], first, scene):
                if len(alternatives) >= scene.max_count:
                    break
                if pair != first and pair not in alternatives:
                    alternatives.append(pair)
        out.append(ReadSubgoal(step.action, step.target, _container(step.container),
                               _container(step.receptacle), tuple(alternatives)))
    return tuple(out)


def _scene_pairs(evidence: InstructionEvidence, step: Step, first: tuple[str, str],
                 scene: SceneAlternatives) -> list[tuple[str, str]]:
    """The target parser's targets for the instruction of a navigation, most probable first, of
    at least ``scene.floor``, each with the first reading's container."""
    suffix = SLICED_SUFFIX if step.target.sliced else ''
    return [(t + suffix, first[1]) for t, lp in evidence.best_targets(scene.max_count + 1)
            if lp >= math.log(scene.floor)]


def _parser_pairs(evidence: InstructionEvidence, step: Step) -> list[tuple[str, str]]:
    """The target parser's most probable pairs for a navigation of the template, named for the
    execution phase (a slice as ``AppleSliced``; no container where the template has none)."""
    if step.container.kind == NONE:
        pairs = [(t, NO_CONTAINER, lp) for t, lp in evidence.best_targets(
            MAX_ALTERNATIVES + 1, NO_CONTAINER)]
    else:
        table = evidence.joint
        order = np.argsort(-table, axis=None)[:MAX_ALTERNATIVES + 1]
        pairs = [(evidence.names.targets[k % table.shape[1]],
                  evidence.names.containers[k // table.shape[1]], float(table.flat[k]))
                 for k in order]
    suffix = SLICED_SUFFIX if step.target.sliced else ''
    return [(t + suffix, _container(c)) for t, c, lp in pairs
            if lp >= math.log(MIN_ALTERNATIVE_PROBABILITY)]


def fallback_subgoals(results: Sequence[ParseResult]) -> tuple[ReadSubgoal, ...]:
    """The per-instruction parsers' reading: the answer when no template fits."""
    out = []
    for r in results:
        if r.is_navigation:
            alts = tuple((c.target, _container(c.container)) for c in r.candidates[1:]
                         if c.probability >= MIN_ALTERNATIVE_PROBABILITY)
            out.append(ReadSubgoal(NAVIGATION, r.target, _container(r.container), '', alts))
        else:
            out.append(ReadSubgoal(r.subgoal_type))
    return tuple(out)


def _fallback_pairs(results: Sequence[ParseResult]) -> dict[int, tuple[str, str]]:
    return {i: (r.target, r.container) for i, r in enumerate(results) if r.is_navigation}


class TaskReader:
    """Parsers + goal model + templates + weights (see the module docstring)."""

    def __init__(self, parser: InstructionParser, goal_model: GoalModel, bank: TemplateBank,
                 constraints: Constraints, weights: Weights | None = None,
                 settings: SearchSettings | None = None,
                 scene: SceneAlternatives | None = None) -> None:
        self.parser, self.goal_model, self.bank = parser, goal_model, bank
        self.constraints = constraints
        self.weights = weights or Weights()
        self.settings = settings or SearchSettings()
        self.scene = scene

    def read(self, goal: str, instructions: Sequence[str]) -> TaskReading:
        """One task; ValueError for an empty or non-text goal or instruction."""
        return self.read_batch([(goal, list(instructions))])[0]

    def read_batch(self, tasks: Sequence[tuple[str, Sequence[str]]]) -> list[TaskReading]:
        for goal, instructions in tasks:
            check_instruction(goal, 'goal text')
            if isinstance(instructions, str) or not instructions:
                raise ValueError('a task needs a list of step-by-step instructions')
            for k, text in enumerate(instructions):
                check_instruction(text, f'instruction {k}')
        evidence = task_evidence(self.parser, [list(t[1]) for t in tasks])
        goals = self.goal_model.log_probs([t[0] for t in tasks])
        return [self._read(list(t[1]), ev, g) for t, ev, g in zip(tasks, evidence, goals,
                                                                    strict=True)]

    def search(self, evidence: Sequence[InstructionEvidence], goal: GoalLogp) -> TaskSearch:
        return TaskSearch(evidence, goal, self.bank, self.constraints, self.weights,
                          self.settings)

    def _read(self, instructions: list[str], evidence: Sequence[InstructionEvidence],
              goal: GoalLogp) -> TaskReading:
        readings = self.search(evidence, goal).readings()
        task_type, p_type = max(goal[TASK_TYPE].items(), key=lambda kv: kv[1])
        if not readings:
            pairs = [(t, instructions[i + 1] if i + 1 < len(instructions) else '')
                     for i, t in enumerate(instructions)]
            results = self.parser.parse_batch(pairs)
            return TaskReading(task_type, math.exp(p_type), fallback_subgoals(results),
                               _fallback_pairs(results), 0.0, fallback=True)
        best = readings[0]
        return TaskReading(best.template.task_type, math.exp(goal[TASK_TYPE][
            best.template.task_type]), reading_subgoals(readings, evidence, self.scene),
            navigation_pairs(best.template, best.assignment), _posteriors(readings)[0],
            readings=tuple(readings))
