"""Per-task accuracy of whole subgoal sequences: the task reader next to the parsers.

A task is one (trajectory, annotation) pair whose instructions align with the plan. Its reading
is right when every subgoal type is right and every navigation's (target, container) is the
target parser's label (:mod:`..parsers.labels`, the rules the target parser was trained with):
what the execution phase needs from language. The per-instruction parsers' reading of a task
is their answer for each instruction (with the next one), as ``--subgoals parser`` uses it.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..parsers.inference import InstructionParser
from ..parsers.labels import (
    DEFAULT_RULES,
    NAVIGATION,
    TargetRules,
    aligned_annotations,
    navigation_target,
    subgoals,
)
from .reader import TaskReader, TaskReading
from .templates import TemplateError, navigation_pairs, template_of


@dataclass(frozen=True)
class GoldTask:
    """One task with what a right reading says."""

    task_id: str
    annotation: int
    floor_plan: str
    task_type: str
    goal: str
    instructions: tuple[str, ...]
    types: tuple[str, ...]
    pairs: Mapping[int, tuple[str, str]]
    expressible: bool  # a template of the rules reproduces its labels


def gold_tasks(trajs: Sequence[Mapping[str, Any]], rules: TargetRules = DEFAULT_RULES,
               directory: str | None = None) -> list[GoldTask]:
    """Every aligned annotation of the trajectories as a task with its labels."""
    from ..parsers.alfred_spatial import locator

    out = []
    for traj in trajs:
        plan = subgoals(traj)
        where = locator(traj, directory) if rules.spatial_containers else None
        pairs = {i: navigation_target(plan, i, rules, where) for i, s in enumerate(plan[:-1])
                 if s['discrete_action']['action'] == NAVIGATION}
        try:
            template_of(traj, pairs)
            expressible = True
        except TemplateError:
            expressible = False
        types = tuple(s['discrete_action']['action'] for s in plan)
        for k, descs in aligned_annotations(traj):
            goal = str(traj['turk_annotations']['anns'][k].get('task_desc', ''))
            out.append(GoldTask(str(traj['task_id']), k, str(traj['scene']['floor_plan']),
                                str(traj['task_type']), goal, tuple(descs), types, pairs,
                                expressible))
    return out


@dataclass(frozen=True)
class TaskVerdict:
    """How one reading of a task compares with its labels."""

    types_right: bool
    pairs_right: bool
    pairs_total: int
    pairs_correct: int

    @property
    def right(self) -> bool:
        return self.types_right and self.pairs_right


def judge(task: GoldTask, types: Sequence[str], pairs: Mapping[int, tuple[str, str]]
          ) -> TaskVerdict:
    """Compare predicted subgoal types and navigation pairs with a task's labels."""
    correct = sum(pairs.get(i) == p for i, p in task.pairs.items())
    return TaskVerdict(tuple(types) == task.types, correct == len(task.pairs), len(task.pairs),
                       correct)


def parser_readings(parser: InstructionParser, tasks: Sequence[GoldTask]
                    ) -> list[tuple[list[str], dict[int, tuple[str, str]]]]:
    """The per-instruction parsers' (types, navigation pairs) for every task."""
    pairs = [(t, task.instructions[i + 1] if i + 1 < len(task.instructions) else '')
             for task in tasks for i, t in enumerate(task.instructions)]
    results = parser.parse_batch(pairs)
    out, k = [], 0
    for task in tasks:
        mine = results[k:k + len(task.instructions)]
        k += len(task.instructions)
        types = [NAVIGATION if r.is_navigation else r.subgoal_type for r in mine]
        out.append((types, {i: (r.target, r.container) for i, r in enumerate(mine)
                            if r.is_navigation}))
    return out


def summarise(tasks: Sequence[GoldTask], verdicts: Sequence[TaskVerdict]) -> dict[str, Any]:
    """Per-task accuracy overall and by task type, with the parts."""
    def rate(flags: Sequence[bool]) -> float:
        return round(sum(flags) / len(flags), 4) if flags else float('nan')

    out: dict[str, Any] = {
        'task_accuracy': rate([v.right for v in verdicts]),
        'all_types_right': rate([v.types_right for v in verdicts]),
        'all_pairs_right': rate([v.pairs_right for v in verdicts]),
        'navigation_pair_accuracy': round(sum(v.pairs_correct for v in verdicts)
                                          / max(1, sum(v.pairs_total for v in verdicts)), 4),
    }
    by_type: dict[str, list[bool]] = defaultdict(list)
    for task, verdict in zip(tasks, verdicts, strict=True):
        by_type[task.task_type].append(verdict.right)
    out['by_task_type'] = {k: {'task_accuracy': rate(v), 'n': len(v)}
                           for k, v in sorted(by_type.items())}
    return out


def reader_verdicts(readings: Sequence[TaskReading], tasks: Sequence[GoldTask]
                    ) -> list[TaskVerdict]:
    return [judge(task, [s.type for s in r.subgoals], r.label_pairs)
            for r, task in zip(readings, tasks, strict=True)]


def compare(reader: TaskReader, tasks: Sequence[GoldTask]) -> dict[str, Any]:
    """The reader's and the parsers' per-task accuracy on the same tasks (JSON-ready)."""
    readings = reader.read_batch([(t.goal or ' '.join(t.instructions[:1]), t.instructions)
                                  for t in tasks])
    mine = reader_verdicts(readings, tasks)
    theirs = [judge(t, types, pairs)
              for t, (types, pairs) in zip(tasks, parser_readings(reader.parser, tasks),
                                           strict=True)]
    task_type = [r.task_type == t.task_type for r, t in zip(readings, tasks, strict=True)]
    in_top = []
    for r, t in zip(readings, tasks, strict=True):
        found = False
        for other in r.readings[:3]:
            found |= judge(t, other.template.actions,
                           navigation_pairs(other.template, other.assignment)).right
        in_top.append(found)
    return {
        'tasks': len(tasks),
        'task_reader': {**summarise(tasks, mine),
                        'task_type_accuracy': round(sum(task_type) / max(1, len(tasks)), 4),
                        'right_reading_in_top3': round(sum(in_top) / max(1, len(tasks)), 4),
                        'fallbacks': sum(r.fallback for r in readings)},
        'parsers': summarise(tasks, theirs),
        'expressible_by_templates': round(sum(t.expressible for t in tasks)
                                          / max(1, len(tasks)), 4),
    }
