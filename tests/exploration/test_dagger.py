"""DAgger data for the multimodal module: the expert's labels from where the module drove.

On two alfred_train trajectories with the shipped checkpoint: with beta 1 (the expert always
executes) every navigation subgoal ends with an executed Stop at or near its target; with beta 0
(the module drives) the recorded previous action is the executed one and the interaction
subgoals still replay (the agent is put back at the expert's end pose after each navigation
subgoal); a label is the first action of a shortest path to the expert's end pose, and Stop
there.
"""

from __future__ import annotations

import numpy as np
import pytest

from amslam_sim.alfred import data as alfred_data

pytestmark = [
    pytest.mark.data,
    pytest.mark.skipif(not alfred_data.has_data(),
                       reason='no ALFRED data directory (set AMSLAM_ALFRED_DATA)'),
]

SPLIT = 'alfred_train'


def _record(beta: float, k: int):  # type: ignore[no-untyped-def]
    from amslam_exploration.multimodal.features import ACTIONS
    from amslam_learning.exploration.dagger import DaggerConfig, _policy, record_dagger_episode
    from amslam_learning.exploration.dataset import trajectory_annotations
    from amslam_sim.alfred import replica as alfred_replica
    from amslam_sim.simulator import SimConfig, Simulator

    config = DaggerConfig(checkpoint_sha256='test', beta=beta)
    provider = alfred_replica.provider()
    refs = provider.trajectory_refs(SPLIT)
    traj = provider.store.trajectory(refs[k])
    spec = provider.trajectory_episode(traj, SPLIT, k, seed=0)
    sim = Simulator(SimConfig(width=128, height=128, max_steps=10**6, max_failures=10**6))
    sim.reset_scene(spec.scene, SPLIT, k, 0, copy=False)
    anns = trajectory_annotations(traj)
    policy = _policy('', config)
    ran: list[str] = []  # the action executed at each policy step
    original = policy.executed

    def spy(action: str) -> None:
        ran.append(action)
        original(action)

    policy.executed = spy  # type: ignore[method-assign]
    try:
        rec, recorder = record_dagger_episode(sim, spec, 64, policy, anns[0]['instructions'],
                                              np.random.default_rng(0), config)
    finally:
        policy.executed = original  # type: ignore[method-assign]
    executed = [ACTIONS.index(a) for a in ran]
    return rec, recorder, executed, spec


@pytest.mark.parametrize('k', [0, 500])
def test_with_beta_1_the_expert_drives_to_a_stop(k: int) -> None:
    from amslam_exploration.multimodal.features import STOP_INDEX

    rec, recorder, executed, _ = _record(1.0, k)
    assert executed == rec.action  # the expert's label is what ran
    assert recorder.ends['cap'] == 0 and recorder.ends['stop'] == len(rec.segments) > 0
    for seg in rec.segments:
        assert rec.action[seg.start + seg.length - 1] == STOP_INDEX
        assert STOP_INDEX not in rec.action[seg.start:seg.start + seg.length - 1]
    assert rec.complete, 'the interaction subgoals replay after the navigation'


@pytest.mark.parametrize('k', [0, 500])
def test_with_beta_0_the_module_drives_and_is_labelled(k: int) -> None:
    from amslam_exploration.multimodal.features import START

    rec, recorder, executed, _ = _record(0.0, k)
    assert recorder.executed_by['expert'] == 0 and recorder.executed_by['policy'] == len(
        rec.action)
    for seg in rec.segments:
        steps = range(seg.start, seg.start + seg.length)
        assert rec.prev_action[seg.start] == START
        for t in steps[1:]:
            assert rec.prev_action[t] == executed[t - 1]  # the executed action, not the label
    assert rec.complete


def test_a_label_is_the_first_action_of_a_shortest_path_and_stop_at_the_end() -> None:
    from amslam_exploration.multimodal.features import ACTION_INDEX, STOP_INDEX
    from amslam_learning.exploration.dagger import DaggerConfig, DaggerRecorder, _policy
    from amslam_sim.alfred import replica as alfred_replica
    from amslam_sim.expert.demonstrations import distance_field
    from amslam_sim.simulator import SimConfig, Simulator

    config = DaggerConfig(checkpoint_sha256='test', stop_near=False)
    provider = alfred_replica.provider()
    refs = provider.trajectory_refs(SPLIT)
    spec = provider.trajectory_episode(provider.store.trajectory(refs[0]), SPLIT, 0, seed=0)
    sim = Simulator(SimConfig(width=128, height=128, max_steps=10**6, max_failures=10**6))
    sim.reset_scene(spec.scene, SPLIT, 0, 0, copy=False)
    first = spec.task.subgoals[0]
    actions = [a.action for a in spec.task.expert_actions if a.subgoal_index == first.index]
    moves = [a for a in actions if a in ACTION_INDEX]
    assert moves, 'the first subgoal of a trajectory is its navigation'
    rec = DaggerRecorder(sim, 64, _policy('', config), [], np.random.default_rng(0), config)
    goal = rec.expert_end(actions)
    start = sim.state
    shortest = distance_field(sim).actions_to(goal.i, goal.j, goal.rotation_deg)
    assert rec.label(goal, '', '') == ACTION_INDEX[shortest[0]]
    assert (sim.state.cell, sim.state.rotation_deg) == (start.cell, start.rotation_deg)
    for a in shortest:
        assert sim.step(a).success
    assert rec.label(goal, '', '') == STOP_INDEX
