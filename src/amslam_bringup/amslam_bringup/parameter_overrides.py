"""`--param NODE.NAME=VALUE`: one node parameter over a variant's, for ablations and checkpoints.

    orchestrate.py eval --variant multimodal-explore \\
        --param exploration_node.multimodal_checkpoint=/work/runs/mm/exploration_transformer.pt ...

Each override is checked against the node's parameter dataclass (its name and its type) before
anything starts, and recorded with the results: the variant's ``parts`` get a ``parameters``
entry listing the overrides (a resumed run must give the same ones), and the row's
``parameters`` hold the values every node was started with.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from collections.abc import Sequence
from typing import Any

from amslam_bringup.launcher import ParameterValue
from amslam_bringup.variants import Variant
from amslam_common.params import ParamSpec, check_value, specs

NODE_PARAMETERS: dict[str, tuple[str, str]] = {
    'sim_node': ('amslam_sim.sim_node', 'SimParameters'),
    'mapping_node': ('amslam_mapping.mapping_node', 'MappingParameters'),
    'planner_node': ('amslam_planning.planner_node', 'PlannerParameters'),
    'exploration_node': ('amslam_exploration.exploration_node', 'ExplorationParameters'),
    'parser_node': ('amslam_interaction.parser_node', 'ParserParameters'),
    'execution_node': ('amslam_interaction.execution_node', 'ExecutionParameters'),
}
"""Per node of the graph, the module and the dataclass that declare its parameters."""

OWN_OPTIONS = {'seed': '--seed', 'subgoal_source': '--subgoals'}
"""Parameters that the command's own options set (a result's seed and subgoals are read there)."""

PARTS_KEY = 'parameters'
"""The key of the overrides in a variant's ``parts`` (and so in every result row)."""


class ParameterOverrideError(ValueError):
    """An override that names no node or parameter, or a value of the wrong type."""


def _specs(node: str) -> dict[str, tuple[Any, ParamSpec]]:
    module, cls = NODE_PARAMETERS[node]
    return specs(getattr(importlib.import_module(module), cls))


def _value(pair: str, name: str, default: Any, spec: ParamSpec, text: str) -> ParameterValue:
    """``text`` read as the type of the parameter's default, then checked as the node would."""
    value: Any = text
    try:
        if isinstance(default, bool):
            if text.lower() not in ('true', 'false'):
                raise ValueError('expected true or false')
            value = text.lower() == 'true'
        elif isinstance(default, int):
            value = int(text)
        elif isinstance(default, float):
            value = float(text)
        elif isinstance(default, list):
            value = json.loads(text)
            if not isinstance(value, list):
                raise ValueError('expected a JSON list')
        return check_value(name, value, default, spec)
    except ValueError as err:  # ParameterError and JSONDecodeError are ValueErrors
        raise ParameterOverrideError(f'--param {pair}: {err}') from None


def parse_overrides(pairs: Sequence[str]) -> dict[str, dict[str, ParameterValue]]:
    """``['node.name=value', ...]`` -> {node: {name: value}}; ParameterOverrideError explains."""
    out: dict[str, dict[str, ParameterValue]] = {}
    for pair in pairs:
        key, eq, text = pair.partition('=')
        node, dot, name = key.partition('.')
        if not eq or not dot or not name:
            raise ParameterOverrideError(f'--param {pair!r}: expected NODE.NAME=VALUE')
        if node not in NODE_PARAMETERS:
            raise ParameterOverrideError(f'--param {pair}: unknown node {node!r} (known: '
                                         f'{", ".join(NODE_PARAMETERS)})')
        if name in OWN_OPTIONS:
            raise ParameterOverrideError(f'--param {pair}: set {name} with '
                                         f'{OWN_OPTIONS[name]}, which the results record')
        declared = _specs(node)
        if name not in declared:
            raise ParameterOverrideError(f'--param {pair}: {node} has no parameter {name!r} '
                                         f'(it has: {", ".join(sorted(declared))})')
        default, spec = declared[name]
        out.setdefault(node, {})[name] = _value(pair, name, default, spec, text)
    return out


def apply_overrides(chosen: Variant, pairs: Sequence[str]) -> Variant:
    """The variant with the overrides on top of its parameters and listed in its parts."""
    if not pairs:
        return chosen
    extra = parse_overrides(pairs)
    overrides = {node: dict(params) for node, params in chosen.overrides.items()}
    for node, params in extra.items():
        overrides.setdefault(node, {}).update(params)
    parts = {**chosen.parts, PARTS_KEY: '; '.join(pairs)}
    return dataclasses.replace(chosen, overrides=overrides, parts=parts)
