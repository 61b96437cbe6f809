"""The AMSLAM node graph: which nodes, with which parameters, ready when."""

from __future__ import annotations

from collections.abc import Mapping

from amslam_bringup.launcher import NodeSpec, ParameterValue

Overrides = Mapping[str, Mapping[str, ParameterValue]]


def amslam_graph(overrides: Overrides | None = None, with_parser: bool = True,
                 preload_alfred: bool = True) -> list[NodeSpec]:
    """The graph; ``overrides`` maps a node name to extra ROS parameters. ``with_parser=False``
    leaves out parser_node (variants whose subgoals come from the oracle do not call it).
    ``preload_alfred=False``: sim_node does not read the ALFRED data in the background at start
    (episode and eval graphs reset to their first task at once: a background read would only
    compete with a procedural split's episode)."""
    overrides = overrides or {}

    def params(name: str) -> dict[str, ParameterValue]:
        chosen = dict(overrides.get(name, {}))
        if name == 'sim_node' and not preload_alfred:
            chosen.setdefault('preload_alfred', False)
        return chosen

    specs = [
        NodeSpec('sim_node', 'amslam_sim', 'sim_node', params('sim_node'),
                 ready_services=('/sim/reset', '/sim/step')),
        NodeSpec('mapping_node', 'amslam_mapping', 'mapping_node', params('mapping_node'),
                 ready_services=('/amslam/mapping/reset',)),
        NodeSpec('planner_node', 'amslam_planning', 'planner_node', params('planner_node'),
                 ready_services=('/amslam/plan_to_object',)),
        NodeSpec('exploration_node', 'amslam_exploration', 'exploration_node',
                 params('exploration_node'), ready_services=('/amslam/exploration/run',)),
        NodeSpec('parser_node', 'amslam_interaction', 'parser_node', params('parser_node'),
                 ready_services=('/amslam/parse_instruction',)),
        NodeSpec('execution_node', 'amslam_interaction', 'execution_node',
                 params('execution_node'), ready_services=('/amslam/execution/run',)),
    ]
    return [s for s in specs if with_parser or s.name != 'parser_node']
