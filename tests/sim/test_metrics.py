"""ALFRED's metrics and the paper's coverage measures against hand-computed numbers."""

from __future__ import annotations

import pytest

from amslam_sim.benchmark.metrics import EpisodeScore, coverage_efficiency, path_weighted, summarise


def ep(success: bool, met: int, total: int, expert: int, agent: int, coverage: int = 0,
       policy: int = 0) -> EpisodeScore:
    return EpisodeScore(success, met, total, expert, agent, coverage, policy)


# Three episodes:
#   A: success, 3/3, L* 20, T 40  -> w = 0.5
#   B: failure, 1/2, L* 10, T 5   -> w = 1 (shorter than the expert)
#   C: success, 4/4, L* 30, T 30  -> w = 1
EPISODES = [ep(True, 3, 3, 20, 40, 10, 20), ep(False, 1, 2, 10, 5, 30, 60),
            ep(True, 4, 4, 30, 30, 0, 0)]


def test_success_rate_and_pooled_goal_conditions() -> None:
    m = summarise(EPISODES)
    assert m['episodes'] == 3
    assert m['sr'] == pytest.approx(2 / 3)
    assert m['gc'] == pytest.approx(8 / 9)  # (3 + 1 + 4) / (3 + 2 + 4), pooled, not averaged


def test_path_length_weighted_metrics() -> None:
    m = summarise(EPISODES)
    # PLW-SR = (1 * 0.5 * 20 + 0 + 1 * 1 * 30) / 60 = 40 / 60
    assert m['plw_sr'] == pytest.approx(40 / 60)
    # PLW-GC = (1 * 0.5 * 20 + 0.5 * 1 * 10 + 1 * 1 * 30) / 60 = 45 / 60
    assert m['plw_gc'] == pytest.approx(45 / 60)


def test_coverage_and_efficiency_are_means_per_task() -> None:
    m = summarise(EPISODES)
    assert m['coverage'] == pytest.approx(40 / 3)
    # efficiencies 0.5, 0.5 and 0 (no exploration steps)
    assert m['coverage_efficiency'] == pytest.approx(1 / 3)
    assert coverage_efficiency(12, 0) == 0.0
    assert coverage_efficiency(12, 48) == 0.25


def test_path_weight() -> None:
    assert ep(True, 1, 1, 20, 40).path_weight == 0.5
    assert ep(True, 1, 1, 20, 10).path_weight == 1.0
    assert ep(True, 1, 1, 20, 20).path_weight == 1.0
    assert path_weighted([1.0], [ep(True, 1, 1, 8, 32)]) == pytest.approx(0.25)


def test_a_perfect_agent_scores_one_everywhere() -> None:
    perfect = [ep(True, 2, 2, 10, 10), ep(True, 3, 3, 25, 7)]
    m = summarise(perfect)
    assert m['sr'] == m['gc'] == m['plw_sr'] == m['plw_gc'] == 1.0


def test_empty_input() -> None:
    assert summarise([]) == {'episodes': 0}


@pytest.mark.parametrize('args, message', [
    ((True, 0, 0, 10, 10), 'at least one goal condition'),
    ((True, 3, 2, 10, 10), 'met 3 of 2'),
    ((True, 1, 1, 0, 10), 'L\\*'),
    ((True, 1, 1, 10, -1), 'negative'),
])
def test_invalid_scores_are_rejected(args: tuple, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ep(*args)
