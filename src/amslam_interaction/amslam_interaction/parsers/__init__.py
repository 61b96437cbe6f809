"""Subgoal parser and target object parser (paper: "Subgoal Parser & Target Object Parser").

The execution phase calls::

    from amslam_interaction.parsers import load_parsers
    parser = load_parsers()                 # shipped checkpoints (or load_parsers(directory))
    result = parser.parse(instruction, next_instruction)   # -> ParseResult

Train and evaluate with ``python -m amslam_interaction.parsers train|eval`` (see ``cli``).
"""

from .inference import InstructionParser, ParseResult, check_instruction, load_parsers
from .labels import NO_CONTAINER, SUBGOAL_TYPES

__all__ = [
    'NO_CONTAINER', 'SUBGOAL_TYPES', 'InstructionParser', 'ParseResult', 'check_instruction',
    'load_parsers',
]
