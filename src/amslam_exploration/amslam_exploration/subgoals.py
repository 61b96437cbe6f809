"""The task's navigation subgoals for the exploration phase, as the learned parsers read them.

The paper's exploration "go[es] through its navigation subgoals one by one, with the subgoal
parser predicting whether a subgoal is for navigation". For every instruction ``i`` the reader
(the learned subgoal and target object parsers, :mod:`amslam_interaction.parsers`) says whether
it is a navigation and, for one, which object type it goes to and where that stands; the
navigation ones become :class:`ExplorationSubgoal` with their instruction and instruction
``i + 1`` (the next, interaction, subgoal's). Never the simulator's ground-truth subgoals.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .policy import ExplorationSubgoal


@dataclass(frozen=True)
class InstructionReading:
    """What a reader says about one instruction (and the one after it)."""

    is_navigation: bool
    target: str = ''
    container: str = ''


Reader = Callable[[str, str], InstructionReading]
"""``(instruction, next instruction or '') -> InstructionReading``."""

NO_CONTAINER = ('', 'None')


def navigation_subgoals(instructions: Sequence[str], read: Reader
                        ) -> tuple[ExplorationSubgoal, ...]:
    """The navigation subgoals among ``instructions``, in order, with their language."""
    out = []
    for i, text in enumerate(instructions):
        following = instructions[i + 1] if i + 1 < len(instructions) else ''
        if not text.strip():
            continue
        reading = read(text, following)
        if reading.is_navigation:
            container = '' if reading.container in NO_CONTAINER else reading.container
            out.append(ExplorationSubgoal(text, following or None, reading.target, container))
    return tuple(out)


class ParserReader:
    """A :data:`Reader` over the learned parsers, loaded on first use (torch stays out of the
    node until a policy reads language). ``directory``: '' for the shipped checkpoints."""

    def __init__(self, directory: str = '') -> None:
        self.directory = directory
        self._parser: Any = None

    def __call__(self, text: str, following: str) -> InstructionReading:
        if self._parser is None:
            from amslam_interaction.parsers.inference import load_parsers

            self._parser = load_parsers(Path(self.directory) if self.directory else None)
        r = self._parser.parse(text, following)
        return InstructionReading(bool(r.is_navigation), str(r.target), str(r.container))
