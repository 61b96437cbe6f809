"""The task reader: one consistent reading of a whole ALFRED task (issue 17).

From the goal text and every step-by-step instruction together, one set of subgoals with their
targets and containers, using the structure of ALFRED's task types as constraints and the
per-instruction parsers' readings as evidence::

    from amslam_interaction.task_reader import load_task_reader
    reader = load_task_reader()                       # shipped checkpoint and parsers
    reading = reader.read(goal_text, instructions)    # -> TaskReading
    reading.subgoals                                  # ReadSubgoal(type, target, container, ...)

Train and evaluate with ``python -m amslam_interaction.task_reader train|eval`` (``cli``);
docs/task_reader.md.
"""

from .checkpoint import TaskReaderCheckpointError, load_task_reader
from .reader import ReadSubgoal, TaskReader, TaskReading

__all__ = ['ReadSubgoal', 'TaskReader', 'TaskReaderCheckpointError', 'TaskReading',
           'load_task_reader']
