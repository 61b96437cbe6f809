"""The graph's ROS_DOMAIN_ID: --domain-id, else the environment's, else random (no graph)."""

from __future__ import annotations

import random

import pytest

from amslam_bringup.graph import amslam_graph
from amslam_bringup.graph_run import choose_domain
from amslam_bringup.worker import owner_of


def test_explicit_then_environment_then_random() -> None:
    assert choose_domain(7, {'ROS_DOMAIN_ID': '9'}) == 7
    assert choose_domain(None, {'ROS_DOMAIN_ID': ' 9 '}) == 9
    drawn = choose_domain(None, {}, span=4, rng=random.Random(1))
    assert 1 <= drawn <= 197


@pytest.mark.parametrize('explicit, env, span, message', [
    (None, {'ROS_DOMAIN_ID': 'x'}, 1, 'not a whole number'),
    (233, {}, 1, r'0 <= id <= 232'),
    (None, {'ROS_DOMAIN_ID': '232'}, 2, r'2 graph\(s\) needs 0 <= id <= 231'),
])
def test_a_domain_out_of_range_is_refused(explicit: int | None, env: dict[str, str], span: int,
                                          message: str) -> None:
    with pytest.raises(ValueError, match=message):
        choose_domain(explicit, env, span=span)


def test_a_stuck_service_names_the_node_that_serves_it() -> None:
    specs = {spec.name: spec for spec in amslam_graph()}
    assert owner_of('/amslam/exploration/run', specs) == 'exploration_node'
    assert owner_of('/sim/evaluate', specs) == 'sim_node'
    assert owner_of('/nobody/here', specs) == ''
