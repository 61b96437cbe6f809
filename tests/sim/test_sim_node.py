"""sim_node through its real services: frames on topics, bad input refused, still serving."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from tests.support.processes import ROS2, running

pytestmark = pytest.mark.graph


class Client:
    """An in-test rclpy node with the sim's service clients and topic recorders."""

    def __init__(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Image

        from amslam_msgs.msg import AgentState, Task
        from amslam_msgs.srv import Evaluate, Reset, Step

        rclpy.init()
        self.node = rclpy.create_node('sim_node_test')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.reset_client = self.node.create_client(Reset, '/sim/reset')
        self.step_client = self.node.create_client(Step, '/sim/step')
        self.eval_client = self.node.create_client(Evaluate, '/sim/evaluate')
        self.Reset, self.Step, self.Evaluate = Reset, Step, Evaluate
        steps = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.images: list[Any] = []
        self.states: list[Any] = []
        self.tasks: list[Any] = []
        self.node.create_subscription(Image, '/camera/image_raw', self.images.append, steps)
        self.node.create_subscription(AgentState, '/amslam/agent_state', self.states.append,
                                      steps)
        self.node.create_subscription(Task, '/amslam/task', self.tasks.append, latched)

    def call(self, client: Any, request: Any) -> Any:
        from amslam_common.calls import call, wait_for_service

        assert wait_for_service(self.executor, client, 60.0), client.srv_name
        return call(self.executor, client, request, 60.0)

    def spin_until(self, predicate: Any, timeout_s: float = 10.0) -> bool:
        import time

        deadline = time.monotonic() + timeout_s
        while not predicate() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def reset(self, split: str = 'valid_unseen', index: int = 0, seed: int = 0) -> Any:
        return self.call(self.reset_client, self.Reset.Request(split=split, index=index, seed=seed))

    def step(self, action: str, mask: Any = None) -> Any:
        from sensor_msgs.msg import Image

        from amslam_common.conversions import to_image_msg

        request = self.Step.Request(action=action, mask=Image() if mask is None
                                    else (mask if isinstance(mask, Image) else to_image_msg(mask)))
        return self.call(self.step_client, request)

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown()


@pytest.fixture(scope='module')
def sim(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Client]:
    log = tmp_path_factory.mktemp('sim') / 'sim_node.log'
    with running([ROS2, 'run', 'amslam_sim', 'sim_node', '--ros-args', '-p',
                  'publish_ground_truth:=true'], log):
        client = Client()
        try:
            yield client
        finally:
            client.close()


def test_reset_publishes_task_and_first_frame(sim: Client) -> None:
    reply = sim.reset('valid_unseen', 0, 0)
    assert reply.success, reply.message
    assert reply.task.task_type and reply.task.instructions and reply.task.expert_steps > 0
    assert sim.spin_until(lambda: sim.tasks and sim.states and sim.images)
    state, image = sim.states[-1], sim.images[-1]
    assert state.step_count == 0 and state.horizon == 30
    assert image.header.stamp == state.header.stamp
    assert (image.width, image.height, image.encoding) == (300, 300, 'rgb8')


def test_the_latest_agent_state_is_latched_for_a_late_echo(sim: Client) -> None:
    import subprocess

    sim.reset('valid_unseen', 0, 0)
    assert sim.step('RotateRight').success
    sim.reset('valid_unseen', 1, 0)
    echo = subprocess.Popen([ROS2, 'topic', 'echo', '/amslam/agent_state', '--once'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:  # keep this test's own readers acknowledging while the echo runs
        assert sim.spin_until(lambda: echo.poll() is not None, timeout_s=60)
        out, err = echo.communicate(timeout=10)
    finally:
        echo.kill()
    assert echo.returncode == 0, err
    assert 'step_count: 0' in out and 'last_action: Reset' in out, out


def test_move_steps_and_states_match(sim: Client) -> None:
    sim.reset('valid_unseen', 0, 0)
    reply = sim.step('RotateRight')
    assert reply.success and reply.state.step_count == 1
    assert sim.spin_until(lambda: sim.states[-1].step_count == 1)
    assert sim.states[-1].rotation == reply.state.rotation


@pytest.mark.parametrize('action, mask, message', [
    ('Fly', None, 'unknown action'),
    ('PickupObject', None, 'needs a bool mask'),
    ('PickupObject', np.zeros((300, 300), np.uint8), 'empty mask'),
    ('PickupObject', np.ones((10, 10), np.uint8), 'the image is 300x300'),
    ('PickupObject', np.ones((300, 300, 3), np.uint8), 'mono8'),
])
def test_bad_steps_are_refused_without_change(sim: Client, action: str, mask: Any,
                                              message: str) -> None:
    sim.reset('valid_unseen', 0, 0)
    before = sim.step('RotateLeft').state
    reply = sim.step(action, mask)
    assert not reply.success and message in reply.message
    after = sim.step('RotateRight').state
    assert after.step_count == before.step_count + 1  # the refused step counted nothing
    assert after.failure_count == before.failure_count


@pytest.mark.parametrize('split, index, message', [
    ('no_such_split', 0, "unknown split 'no_such_split'"),
    ('valid_unseen', 100000, 'out of range'),
    ('valid_unseen', -1, 'out of range'),
])
def test_bad_resets_are_refused(sim: Client, split: str, index: int, message: str) -> None:
    reply = sim.reset(split, index, 0)
    assert not reply.success and message in reply.message
    assert sim.reset('valid_unseen', 0, 0).success  # still serving


def test_step_after_the_episode_ended(sim: Client) -> None:
    sim.reset('valid_unseen', 0, 0)
    for _ in range(30):  # LookUp at the limit fails; 10 failures end the episode
        reply = sim.step('LookUp')
        if reply.state.episode_done:
            break
    assert reply.state.episode_done
    late = sim.step('RotateLeft')
    assert not late.success and 'ended' in late.message
    judged = sim.call(sim.eval_client, sim.Evaluate.Request())
    assert judged.success and judged.goal_conditions_total >= 1 and not judged.task_success


def test_oracle_services_answer_and_refuse(sim: Client) -> None:
    from amslam_msgs.srv import ExpertNavigation, GetObjectMask, GetSubgoals

    reset = sim.reset('valid_unseen', 0, 0)
    subgoals = sim.call(sim.node.create_client(GetSubgoals, '/sim/gt/subgoals'),
                        GetSubgoals.Request())
    assert subgoals.success and len(subgoals.subgoals) == len(reset.task.instructions)
    assert subgoals.subgoals[0].type == 'GotoLocation'
    assert all(s.source == 'oracle' for s in subgoals.subgoals)
    expert = sim.node.create_client(ExpertNavigation, '/sim/gt/expert_navigation')
    route = sim.call(expert, ExpertNavigation.Request(subgoal_index=0))
    assert route.success and route.actions
    for action in route.actions:
        assert sim.step(action).success
    first = subgoals.subgoals[1]
    target = first.container or first.target  # contents of a closed receptacle are hidden
    masks = sim.node.create_client(GetObjectMask, '/sim/gt/object_mask')
    found = sim.call(masks, GetObjectMask.Request(object_type=target))
    assert found.success and found.area > 0 and found.mask.encoding == 'mono8'
    other = sim.call(masks, GetObjectMask.Request(object_type=target,
                                                  exclude_object_ids=[found.object_id]))
    assert (other.success and other.object_id != found.object_id) or (
        not other.success and f"no other '{target}'" in other.message), other.message
    missing = sim.call(masks, GetObjectMask.Request(object_type='Spaceship'))
    assert not missing.success and 'Spaceship' in missing.message
    bad = sim.call(expert, ExpertNavigation.Request(subgoal_index=99))
    assert not bad.success and 'out of range' in bad.message


def test_expert_route_to_an_interaction(sim: Client) -> None:
    from amslam_msgs.srv import ExpertNavigation, GetSubgoals

    sim.reset('valid_unseen', 0, 0)
    subgoals = sim.call(sim.node.create_client(GetSubgoals, '/sim/gt/subgoals'),
                        GetSubgoals.Request()).subgoals
    expert = sim.node.create_client(ExpertNavigation, '/sim/gt/expert_navigation')
    container = subgoals[1].container  # valid_unseen 0: the bowl is in a closed cabinet
    route = sim.call(expert, ExpertNavigation.Request(action='OpenObject',
                                                      object_type=container))
    assert route.success and route.actions, route.message
    for action in route.actions:
        assert sim.step(action).success
    from amslam_msgs.srv import GetObjectMask

    found = sim.call(sim.node.create_client(GetObjectMask, '/sim/gt/object_mask'),
                     GetObjectMask.Request(object_type=container))
    assert sim.step('OpenObject', found.mask).success
    unknown = sim.call(expert, ExpertNavigation.Request(action='OpenObject',
                                                        object_id='Cabinet|nowhere'))
    assert not unknown.success and 'unknown objectId' in unknown.message


def _has_alfred_data() -> bool:
    from amslam_sim.alfred import data as alfred_data

    return alfred_data.has_data()


@pytest.mark.skipif(not _has_alfred_data(), reason='no ALFRED data directory (AMSLAM_ALFRED_DATA)')
def test_reset_accepts_alfred_splits(sim: Client) -> None:
    reply = sim.reset('alfred_valid_seen', 3, 0)
    assert reply.success, reply.message
    task = reply.task
    assert task.split == 'alfred_valid_seen' and task.index == 3
    assert task.scene_id.startswith('FloorPlan') and task.goal_text and task.instructions
    assert sim.spin_until(lambda: sim.tasks and sim.tasks[-1].split == 'alfred_valid_seen')
    assert sim.step('RotateRight').success
    unknown = sim.reset('alfred_no_such_file', 0, 0)
    assert not unknown.success and 'alfred_no_such_file' in unknown.message
    out_of_range = sim.reset('alfred_valid_seen', 10 ** 6, 0)
    assert not out_of_range.success and 'out of range' in out_of_range.message
    assert sim.reset('valid_unseen', 0, 0).success  # still serving
