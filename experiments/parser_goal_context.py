"""Experiment (not part of the shipped parsers): the target parser with more language context.

Trains the target object parser exactly as ``python -m amslam_interaction.parsers train`` does,
except that every example's next instruction is followed by the annotation's goal text
(``task_desc``): ``<next instruction> goal <goal text>``. The shipped parser reads only the two
instructions (the paper's input). Result on alfred_dev_unseen (docs/parsers.md, "Measured
candidates"): target and container 0.867 against 0.866, within the spread of two seeds of the
shipped recipe (0.863, 0.866), so the option was not kept.

    .venv/bin/python experiments/parser_goal_context.py train --which target --out runs/t-goal

The checkpoint it writes expects the goal text after the next instruction; the shipped
``InstructionParser`` does not pass one, so do not serve it from parser_node.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from dataclasses import replace
from typing import Any

from amslam_interaction.parsers import cli, labels

_target_examples = labels.target_examples


def target_examples_with_goal(trajs: Iterable[dict[str, Any]],
                              rules: labels.TargetRules = labels.DEFAULT_RULES,
                              directory: str | None = None) -> list[labels.TargetExample]:
    """labels.target_examples with ``goal <task_desc>`` appended to every next instruction."""
    trajs = list(trajs)
    goals = {(t['task_id'], k): ann.get('task_desc', '')
             for t in trajs for k, ann in enumerate(t['turk_annotations']['anns'])}
    return [replace(r, next_text=f'{r.next_text} goal {goals[(r.trajectory, r.annotation)]}')
            for r in _target_examples(trajs, rules, directory)]


if __name__ == '__main__':
    cli.target_examples = target_examples_with_goal  # the CLI's training, these examples
    sys.exit(cli.main(sys.argv[1:]))
