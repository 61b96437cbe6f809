"""`--param NODE.NAME=VALUE`: a node parameter over a variant's, checked before anything starts,
recorded with the results, passed to every worker, and a resumed run must give the same ones."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from amslam_bringup.episodes import chosen_variant, episode_args
from amslam_bringup.parameter_overrides import (
    PARTS_KEY,
    ParameterOverrideError,
    apply_overrides,
    parse_overrides,
)
from amslam_bringup.results import ResultsError, check_same_run
from amslam_bringup.variants import variant
from amslam_bringup.workers import WorkerConfig, worker_argv


def test_values_are_read_as_the_parameters_type() -> None:
    got = parse_overrides(['exploration_node.multimodal_checkpoint=/runs/mm/x.pt',
                           'exploration_node.max_steps=300',
                           'mapping_node.small_object_tau=0.7',
                           'exploration_node.multimodal_explored_area=false'])
    assert got == {'exploration_node': {'multimodal_checkpoint': '/runs/mm/x.pt',
                                        'max_steps': 300, 'multimodal_explored_area': False},
                   'mapping_node': {'small_object_tau': 0.7}}


@pytest.mark.parametrize(('pair', 'why'), [
    ('exploration_node.max_steps', 'NODE.NAME=VALUE'),
    ('nowhere_node.x=1', 'unknown node'),
    ('exploration_node.nothing=1', 'has no parameter'),
    ('exploration_node.max_steps=many', 'invalid literal'),
    ('exploration_node.policy=teleport', 'not one of'),
    ('exploration_node.multimodal_explored_area=yes', 'true or false'),
    ('exploration_node.seed=3', '--seed'),
    ('execution_node.subgoal_source=parser', '--subgoals'),
])
def test_a_bad_override_is_refused_with_its_reason(pair: str, why: str) -> None:
    with pytest.raises(ParameterOverrideError, match=why):
        parse_overrides([pair])


def test_overrides_land_on_the_variant_and_are_listed_in_its_parts() -> None:
    base = variant('multimodal-explore')
    pairs = ['exploration_node.multimodal_checkpoint=/runs/mm/x.pt']
    chosen = apply_overrides(base, pairs)
    assert chosen.overrides['exploration_node']['multimodal_checkpoint'] == '/runs/mm/x.pt'
    assert chosen.overrides['exploration_node']['policy'] == 'multimodal'  # the variant's stays
    assert chosen.parts[PARTS_KEY] == pairs[0]
    assert PARTS_KEY not in base.parts and apply_overrides(base, []) is base


def test_the_command_line_reaches_the_variant_and_every_worker(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    episode_args(parser)
    args = parser.parse_args(['--variant', 'multimodal-explore',
                              '--param', 'exploration_node.max_steps=120',
                              '--param', 'mapping_node.small_object_tau=0.7'])
    chosen = chosen_variant(args)
    assert chosen.overrides['exploration_node']['max_steps'] == 120
    assert chosen.overrides['mapping_node']['small_object_tau'] == 0.7
    config = WorkerConfig('alfred_dev_unseen', chosen.name, 'oracle', 0, 600.0, 60.0,
                          params=tuple(args.param))
    argv = worker_argv(config, 0, 12, tmp_path)
    k = argv.index('--param')
    assert argv[k:k + 4] == ['--param', 'exploration_node.max_steps=120',
                             '--param', 'mapping_node.small_object_tau=0.7']


def test_a_resumed_run_must_give_the_same_overrides() -> None:
    row = {'variant': 'multimodal-explore', 'parts': {PARTS_KEY: 'exploration_node.max_steps=120'},
           'parameters': {}}
    check_same_run([row], 'multimodal-explore', 'oracle', 'exploration_node.max_steps=120')
    with pytest.raises(ResultsError, match='--param'):
        check_same_run([row], 'multimodal-explore', 'oracle', '')
    with pytest.raises(ResultsError, match='--param'):
        check_same_run([{**row, 'parts': {}}], 'multimodal-explore', 'oracle',
                       'exploration_node.max_steps=120')
