"""The per-episode wall-clock limit and the row of an episode that did not finish."""

from __future__ import annotations

import pytest

from amslam_bringup.limits import Deadline, EpisodeError, EpisodeTimeoutError, failure_row
from amslam_bringup.report import build_summary


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_a_call_waits_for_its_cap_or_what_is_left() -> None:
    clock = Clock()
    deadline = Deadline(60.0, clock)
    assert deadline.budget(15.0, 'reset') == 15.0
    clock.now += 50.0
    assert deadline.budget(15.0, 'exploration') == pytest.approx(10.0)
    clock.now += 10.0
    assert deadline.expired()
    with pytest.raises(EpisodeTimeoutError, match=r'60 s reached in execution \(waiting for /x\)'):
        deadline.budget(15.0, 'execution', '/x')


def test_a_limit_must_be_positive() -> None:
    with pytest.raises(ValueError, match='positive'):
        Deadline(0.0)


def test_an_unknown_error_kind_is_refused() -> None:
    with pytest.raises(ValueError, match='known: timeout'):
        EpisodeError('hiccup', 'why')


BASE = {'split': 'valid_unseen', 'index': 7, 'seed': 0, 'variant': 'oracle-random-explore',
        'parts': {}, 'parameters': {}}


def test_a_failure_row_counts_as_a_failed_episode_with_its_reason() -> None:
    tail = '\n'.join(f'line {i}' for i in range(30))
    error = EpisodeError('node_died', "node 'sim_node' died (signal 9)", 'sim_node', tail)
    known = {**BASE, 'task_type': 'pick_and_place_simple', 'expert_steps': 40}
    row = failure_row(known, error, 12.3456)
    assert row['success'] is False and row['wall_time_s'] == 12.346
    assert (row['goal_conditions_met'], row['goal_conditions_total']) == (0, 1)
    assert row['expert_steps'] == 40 and row['task_type'] == 'pick_and_place_simple'
    assert row['error']['node'] == 'sim_node' and row['error']['log'][-1] == 'line 29'
    assert len(row['error']['log']) == 15
    judged = {'goal_conditions_met': 1, 'goal_conditions_total': 3, 'steps': 80, 'failures': 2}
    timed_out = failure_row(BASE, EpisodeError('timeout', 'limit'), 600.0, judged)
    assert (timed_out['goal_conditions_met'], timed_out['goal_conditions_total']) == (1, 3)
    assert timed_out['steps'] == 80 and timed_out['task_type'] == 'unknown'
    summary = build_summary([row, timed_out])
    assert summary['episodes'] == 2 and summary['sr'] == 0.0
    assert summary['gc'] == pytest.approx(1 / 4)
    assert summary['errors'] == {'node_died': 1, 'timeout': 1}
    assert [f['index'] for f in summary['failed_episodes']] == [7, 7]


def test_the_patient_waits_are_parameters_the_nodes_declare_and_a_variant_wins() -> None:
    from amslam_bringup.limits import PATIENT_WAITS, patient, patient_variant
    from amslam_bringup.variants import variant
    from amslam_common.params import check_value, specs
    from tests.bringup.test_variants import parameters_of

    for node, waits in PATIENT_WAITS.items():
        declared = specs(parameters_of(node))
        for key, value in waits.items():
            default, spec = declared[key]
            check_value(key, value, default, spec)
    merged = patient({'planner_node': {'map_wait_s': 5.0, 'use_backup_steps': False}})
    assert merged['planner_node'] == {'map_wait_s': 5.0, 'use_backup_steps': False}
    assert merged['exploration_node']['step_timeout_s'] == 60.0
    chosen = patient_variant(variant('oracle-random-explore'))
    assert chosen.overrides['execution_node']['service_timeout_s'] == 120.0
    assert chosen.overrides['exploration_node']['policy'] == 'random'
