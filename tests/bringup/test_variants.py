"""Every variant sets only parameters its nodes declare, with values they accept."""

from __future__ import annotations

import importlib

import pytest

from amslam_bringup.variants import VARIANTS, variant
from amslam_common.params import ParameterError, check_value, specs

# node -> its typed parameters (module:class)
NODE_PARAMETERS = {
    'sim_node': 'amslam_sim.sim_node:SimParameters',
    'mapping_node': 'amslam_mapping.mapping_node:MappingParameters',
    'exploration_node': 'amslam_exploration.exploration_node:ExplorationParameters',
    'planner_node': 'amslam_planning.planner_node:PlannerParameters',
    'parser_node': 'amslam_interaction.parser_node:ParserParameters',
    'execution_node': 'amslam_interaction.execution_node:ExecutionParameters',
}


def parameters_of(node: str) -> type:
    module, name = NODE_PARAMETERS[node].split(':')
    return getattr(importlib.import_module(module), name)  # type: ignore[no-any-return]


@pytest.mark.parametrize('name', sorted(VARIANTS))
@pytest.mark.parametrize('subgoals', ['oracle', 'parser'])
def test_every_key_of_every_variant_is_declared_by_its_node(name: str, subgoals: str) -> None:
    for node, overrides in variant(name, subgoals).overrides.items():
        declared = specs(parameters_of(node))
        unknown = sorted(set(overrides) - set(declared))
        assert not unknown, f'{name}: {node} declares no {unknown}'
        for key, value in overrides.items():
            default, spec = declared[key]
            check_value(key, value, default, spec)  # raises ParameterError when not allowed


def test_a_typo_or_a_bad_choice_is_caught() -> None:
    declared = specs(parameters_of('mapping_node'))
    assert 'local_predictr' not in declared
    default, spec = declared['local_predictor']
    with pytest.raises(ParameterError, match="not one of: neural, oracle"):
        check_value('local_predictor', 'bogus', default, spec)


def test_every_variant_names_its_oracle_parts() -> None:
    for name in VARIANTS:
        for subgoals in ('oracle', 'parser'):
            v = variant(name, subgoals)
            assert v.parts, name
            oracle = [part for part, what in v.parts.items() if what.startswith('oracle')]
            assert ('subgoals' in oracle) == (subgoals == 'oracle')
            said = v.description.split('ORACLE: ', 1)
            assert all(part in said[-1] for part in oracle) and (len(said) == 2) == bool(oracle)


def test_the_learned_perception_multimodal_row_differs_from_learned_perception_by_exploration(
        ) -> None:
    base = variant('learned-perception', 'parser')
    row = variant('learned-perception-multimodal-explore', 'parser')
    assert row.overrides['exploration_node']['policy'] == 'multimodal'
    assert row.overrides['sim_node']['publish_ground_truth'] is False
    assert {n: {k: v for k, v in o.items() if k != 'policy'} for n, o in row.overrides.items()} \
        == {n: {k: v for k, v in o.items() if k != 'policy'} for n, o in base.overrides.items()}
    assert {k for k, v in row.parts.items() if v.startswith('oracle')} == set()


def test_learned_perception_takes_the_sightings_and_the_agreement_rule() -> None:
    """The settings chosen on the held-out train floor plans (docs/neural_slam.md); the node
    defaults stay the paper's (no sightings, max-pooling) for every other variant."""
    from amslam_mapping.mapping_node import MappingParameters

    mapping = variant('learned-perception', 'parser').overrides['mapping_node']
    assert mapping['detector_sighting_query'] > 0
    assert mapping['map_agreement_navigable'] > 0 and mapping['map_agreement_objects'] > 0
    defaults = MappingParameters()
    assert defaults.detector_sighting_query == 0.0
    assert defaults.map_agreement_navigable == defaults.map_agreement_objects == 0.0
    assert 'detector_sighting_query' not in variant('oracle-random-explore').overrides.get(
        'mapping_node', {})
