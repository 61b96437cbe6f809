"""Where the execution phase gets its subgoals (no rclpy: the node passes service callables).

- :class:`OracleSubgoalSource` (ORACLE): the ground-truth subgoals of the task, from the
  simulator's ``/sim/gt/subgoals``.
- :class:`ParserSubgoalSource`: one ``/amslam/parse_instruction`` call per step-by-step
  instruction with the one after it (the paper's subgoal parser and target object parser). A
  navigation instruction gives ``GotoLocation`` with the parsed target and container; any other
  gives its subgoal type, whose object the interaction policy takes from the context (the
  preceding navigation's target, or the held object). The target parser's next most probable
  readings (probability at least ``min_alternative_probability``) go with a navigation subgoal
  as ``alternatives``, for the execution phase to fall back on when its map has no sign of the
  first.
- :class:`TaskSubgoalSource`: one ``/amslam/parse_task`` call with the goal text and every
  instruction (the task reader, docs/task_reader.md): one consistent reading of the whole task,
  every subgoal with its objects named, and for each navigation the next readings' (target,
  container) pairs as ``alternatives``.

A source is handed the task's language only (``subgoals(instructions, goal_text)``): the ORACLE
source asks the simulator for the ground truth itself; the learned ones see nothing else.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from amslam_common.vocabulary import SUBGOAL_TYPES

NAVIGATION = 'GotoLocation'
NO_CONTAINER = ('', 'None', 'none')
MIN_ALTERNATIVE_PROBABILITY = 0.05


class SubgoalSourceError(RuntimeError):
    """No subgoals could be obtained; the message says why."""


@dataclass(frozen=True)
class Subgoal:
    """One high-level subgoal (amslam_msgs/Subgoal as plain data).

    Attributes:
        index: position in the task (ALFRED's high-level subgoal index).
        type: one of SUBGOAL_TYPES.
        target: object type the subgoal goes to / acts on ('' when the source does not say).
        container: receptacle type the target stands in ('' for none).
        receptacle: PutObject: where the held object goes ('' when the source does not say).
        instruction: the step-by-step instruction.
        source: ``oracle``, ``parser`` or ``task``.
        object_ids: ORACLE only: the instances the expert planned (target first; for a
            navigation subgoal, the instance its interaction pose is for); empty from the
            parser.
        alternatives: parser and task sources, navigation: other (target, container) readings
            of the instruction, most probable first (container '' for none).
    """

    index: int
    type: str
    target: str = ''
    container: str = ''
    receptacle: str = ''
    instruction: str = ''
    source: str = 'oracle'
    object_ids: tuple[str, ...] = ()
    alternatives: tuple[tuple[str, str], ...] = ()

    @property
    def is_navigation(self) -> bool:
        return self.type == NAVIGATION

    def describe(self) -> str:
        """``GotoLocation Apple (in CounterTop)``-style summary."""
        parts = [self.type, self.target or '?']
        if self.container:
            parts.append(f'(in {self.container})')
        if self.receptacle:
            parts.append(f'-> {self.receptacle}')
        return ' '.join(parts)


def _container(name: str) -> str:
    return '' if name.strip() in NO_CONTAINER else name.strip()


def subgoal_from_msg(msg: Any) -> Subgoal:
    """A Subgoal from an amslam_msgs/Subgoal (duck-typed)."""
    return Subgoal(int(msg.index), str(msg.type), str(msg.target).strip(),
                   _container(str(msg.container)), str(msg.receptacle).strip(),
                   str(msg.instruction), str(msg.source) or 'oracle',
                   tuple(str(i) for i in getattr(msg, 'object_ids', ()) if str(i)))


class SubgoalSource(ABC):
    """Gives the subgoals of the current task."""

    name: str = ''

    @abstractmethod
    def subgoals(self, instructions: Sequence[str], goal_text: str = '') -> list[Subgoal]:
        """The task's subgoals in order from its step-by-step instructions (and its goal text,
        for the sources that read it); SubgoalSourceError when there are none to be had."""


class OracleSubgoalSource(SubgoalSource):
    """ORACLE: the simulator's ground-truth subgoals.

    Args:
        fetch: calls ``/sim/gt/subgoals`` and returns its response (``success``, ``message``,
            ``subgoals``); raises SubgoalSourceError when the service cannot be reached.
    """

    name = 'oracle'

    def __init__(self, fetch: Callable[[], Any]) -> None:
        self.fetch = fetch

    def subgoals(self, instructions: Sequence[str], goal_text: str = '') -> list[Subgoal]:
        reply = self.fetch()
        if not reply.success:
            raise SubgoalSourceError(f'/sim/gt/subgoals refused: {reply.message}')
        out = [subgoal_from_msg(m) for m in reply.subgoals]
        if not out:
            raise SubgoalSourceError('/sim/gt/subgoals returned no subgoals')
        for sg in out:
            if sg.type not in SUBGOAL_TYPES:
                raise SubgoalSourceError(f'ground-truth subgoal {sg.index} has unknown type '
                                         f'{sg.type!r}')
        return out


class ParserSubgoalSource(SubgoalSource):
    """The learned subgoal and target object parsers, one call per instruction.

    Args:
        parse: ``parse(instruction, next_instruction)`` calls ``/amslam/parse_instruction`` and
            returns its response; raises SubgoalSourceError when the service cannot be reached.
    """

    name = 'parser'

    def __init__(self, parse: Callable[[str, str], Any],
                 min_alternative_probability: float = MIN_ALTERNATIVE_PROBABILITY) -> None:
        self.parse = parse
        self.min_alternative_probability = min_alternative_probability

    def subgoals(self, instructions: Sequence[str], goal_text: str = '') -> list[Subgoal]:
        texts = _instruction_texts(instructions)
        out = []
        for i, text in enumerate(texts):
            following = texts[i + 1] if i + 1 < len(texts) else ''
            reply = self.parse(text, following)
            if not reply.success:
                raise SubgoalSourceError(f'instruction {i} ({text!r}) could not be parsed: '
                                         f'{reply.message}')
            out.append(self._subgoal(i, text, reply))
        return out

    def _alternatives(self, reply: Any, first: tuple[str, str]) -> tuple[tuple[str, str], ...]:
        targets = list(getattr(reply, 'candidate_targets', ()))
        containers = list(getattr(reply, 'candidate_containers', ()))
        probs = list(getattr(reply, 'candidate_probabilities', ()))
        out: list[tuple[str, str]] = []
        for target, container, p in zip(targets, containers, probs, strict=False):
            pair = (str(target).strip(), _container(str(container)))
            if (pair[0] and float(p) >= self.min_alternative_probability and pair != first
                    and pair not in out):
                out.append(pair)
        return tuple(out)

    def _subgoal(self, index: int, text: str, reply: Any) -> Subgoal:
        if reply.is_navigation:
            first = (str(reply.target).strip(), _container(str(reply.container)))
            return Subgoal(index, NAVIGATION, *first, '', text, 'parser',
                           alternatives=self._alternatives(reply, first))
        kind = str(reply.subgoal_type)
        if kind not in SUBGOAL_TYPES:
            raise SubgoalSourceError(f'instruction {index}: the parser gave unknown subgoal type '
                                     f'{kind!r}')
        return Subgoal(index, kind, '', '', '', text, 'parser')


def _instruction_texts(instructions: Sequence[str]) -> list[str]:
    texts = [str(t) for t in instructions]
    if not texts or not any(t.strip() for t in texts):
        raise SubgoalSourceError('the task has no step-by-step instructions to parse')
    return texts


class TaskSubgoalSource(SubgoalSource):
    """The task reader: the whole task in one ``/amslam/parse_task`` call.

    Args:
        parse_task: ``parse_task(goal_text, instructions)`` calls ``/amslam/parse_task`` and
            returns its response; raises SubgoalSourceError when the service cannot be reached.
            It is given the task's language and nothing else.
    """

    name = 'task'

    def __init__(self, parse_task: Callable[[str, list[str]], Any]) -> None:
        self.parse_task = parse_task

    def subgoals(self, instructions: Sequence[str], goal_text: str = '') -> list[Subgoal]:
        texts = _instruction_texts(instructions)
        goal = str(goal_text).strip() or ' '.join(texts)  # a task without a goal text
        reply = self.parse_task(goal, texts)
        if not reply.success:
            raise SubgoalSourceError(f'the task could not be read: {reply.message}')
        if len(reply.subgoals) != len(texts):
            raise SubgoalSourceError(f'the task reader gave {len(reply.subgoals)} subgoals for '
                                     f'{len(texts)} instructions')
        alternatives = _alternatives_by_subgoal(reply)
        out = []
        for i, msg in enumerate(reply.subgoals):
            sg = subgoal_from_msg(msg)
            if sg.type not in SUBGOAL_TYPES:
                raise SubgoalSourceError(f'the task reader gave subgoal {i} the unknown type '
                                         f'{sg.type!r}')
            out.append(Subgoal(i, sg.type, sg.target, sg.container, sg.receptacle, texts[i],
                               'task', alternatives=alternatives.get(i, ())))
        return out


def _alternatives_by_subgoal(reply: Any) -> dict[int, tuple[tuple[str, str], ...]]:
    found: dict[int, list[tuple[str, str]]] = {}
    rows = zip(getattr(reply, 'alternative_subgoal', ()),
               getattr(reply, 'alternative_targets', ()),
               getattr(reply, 'alternative_containers', ()), strict=False)
    for index, target, container in rows:
        pair = (str(target).strip(), _container(str(container)))
        if pair[0] and pair not in found.setdefault(int(index), []):
            found[int(index)].append(pair)
    return {i: tuple(pairs) for i, pairs in found.items()}
