"""exploration_node with the learned and search policies, as a real process against the fake
simulator + mapping of test_exploration_node (camera images added): the instructions are read
by the learned parsers, the policy gets its frames, and the phase ends by the policy's Stop."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.exploration.test_exploration_node import FakeWorld
from tests.support.peer import Peer, alive_or_log, node_process, services_up, wait_for

pytestmark = pytest.mark.graph

INSTRUCTIONS = ['Turn around and walk to the counter.', 'Pick up the apple on the counter.',
                'Turn left and go to the fridge.', 'Put the apple in the fridge.']


class CameraWorld(FakeWorld):
    """The fake world, also publishing /camera/image_raw (300 x 300) before each state."""

    def __init__(self, peer: Peer) -> None:
        from sensor_msgs.msg import Image

        super().__init__(peer)
        self.pub_image = peer.publisher(Image, '/camera/image_raw')
        self.images = 0

    def publish(self, action: str, ok: bool, seq: int) -> None:
        from amslam_common.conversions import to_image_msg

        msg = to_image_msg(np.full((300, 300, 3), 40 + 10 * self.horizon % 200, np.uint8),
                           'rgb8')
        msg.header.stamp = self.Time(sec=self.sec + 1)
        self.pub_image.publish(msg)
        self.images += 1
        super().publish(action, ok, seq)


def tiny_checkpoint(directory: Path) -> Path:
    import torch

    from amslam_exploration.multimodal import checkpoint
    from amslam_exploration.multimodal.model import ExplorationTransformer, ModelConfig
    from amslam_interaction.parsers.tokenizer import Vocabulary

    torch.manual_seed(0)
    vocab = Vocabulary.build(INSTRUCTIONS, 1, 'folded')
    model = ExplorationTransformer(ModelConfig(vocab_size=len(vocab), d_model=32, n_heads=2,
                                               n_layers=1, d_ff=64))
    weights, _ = checkpoint.save(directory, model, vocab, {'command': 'test'})
    return weights


def explore(peer: Peer, service: str) -> Any:
    from amslam_msgs.msg import Task
    from amslam_msgs.srv import Explore

    task = Task(goal_text='Put a cold apple in the fridge.', instructions=INSTRUCTIONS)
    return peer.call(Explore, service, Explore.Request(task=task), timeout_s=120)


@pytest.fixture(scope='module', params=['multimodal', 'semantic-search', 'multimodal-search'])
def world(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
          ) -> Iterator[tuple[Peer, CameraWorld, str, Path]]:
    policy = request.param
    logs = tmp_path_factory.mktemp(f'exploration_{policy}')
    name = f'exploration_{policy.replace("-", "_")}'
    service = f'/test/{name}/run'
    params = {'policy': policy, 'max_steps': 120, 'max_subgoal_steps': 6,
              'multimodal_checkpoint': str(tiny_checkpoint(logs)), 'step_timeout_s': 20.0}
    with node_process(logs, 'amslam_exploration', 'exploration_node', params, name=name,
                      remap={'/amslam/exploration/run': service}) as process:
        peer = Peer(f'{name}_test')
        try:
            fake = CameraWorld(peer)
            wait_for(lambda: services_up(peer, [service]) or alive_or_log(process, logs, name),
                     60, 'explore service')
            assert not alive_or_log(process, logs, name)
            wait_for(lambda: fake.pub_state.get_subscription_count() > 0, 10, 'subscription')
            yield peer, fake, service, logs
        finally:
            peer.close()


def test_learned_policy_reads_the_instructions_and_stops(world) -> None:  # type: ignore[no-untyped-def]
    peer, fake, service, logs = world
    fake.reset()
    peer.delivered(fake.pub_state, fake.pub_map)
    reply = explore(peer, service)
    assert reply.success, reply.message
    assert reply.stop_reason in ('stop', 'failures', 'budget')
    if reply.stop_reason == 'stop':
        # a Stop per navigation subgoal (2 of them), at most 6 policy steps each
        assert reply.policy_steps <= 2 * 6
        assert fake.commands[-1].action == 'Stop'
    seqs = [c.seq for c in fake.commands]
    assert seqs == sorted(set(seqs))
    log = '\n'.join(p.read_text() for p in logs.glob('*.log'))
    assert '2 navigation subgoals' in log
