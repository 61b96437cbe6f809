"""mapping_node as a real process, fed frames rendered by the simulator core from the test."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from amslam_sim.scenes import procedural
from tests.support.peer import Peer, alive_or_log, node_process, services_up, wait_for

pytestmark = pytest.mark.graph
_SECONDS = itertools.count(101)


class FrameSource:
    """Renders frames with amslam_sim's Simulator and publishes them as sim_node would."""

    def __init__(self, peer: Peer) -> None:
        from builtin_interfaces.msg import Time
        from sensor_msgs.msg import Image

        from amslam_msgs.msg import AgentState, ExplorationCommand, InstanceTable
        from amslam_sim.simulator import Simulator

        self.Time, self.AgentState = Time, AgentState
        self.sim = Simulator()
        self.peer = peer
        self.pub = {name: peer.publisher(Image, topic) for name, topic in (
            ('depth', '/sim/gt/depth'), ('ids', '/sim/gt/instance_ids'),
            ('rgb', '/camera/image_raw'))}
        self.pub_state = peer.publisher(AgentState, '/amslam/agent_state')
        self.pub_table = peer.publisher(InstanceTable, '/sim/gt/instance_table', latched=True)
        self.pub_cmd = peer.publisher(ExplorationCommand, '/amslam/exploration/cmd')
        self.InstanceTable, self.ExplorationCommand = InstanceTable, ExplorationCommand

    def table(self) -> dict[int, tuple[str, str]]:
        return {i: (v.object_id, v.object_type) for i, v in self.sim.instance_table().items()}

    def stamp(self) -> Any:
        """Strictly increasing over the whole module, as sim_node's stamps are."""
        return self.Time(sec=next(_SECONDS), nanosec=0)

    def reset(self, rgb: Any = None) -> Any:
        procedural.start_layout(self.sim, 'kitchen', 0)
        table = self.table()
        msg = self.InstanceTable(ids=list(table), object_ids=[v[0] for v in table.values()],
                                 object_types=[v[1] for v in table.values()])
        msg.header.stamp = self.stamp()
        self.pub_table.publish(msg)
        return self.publish_frame('Reset', True, 0, rgb)

    def step(self, action: str, seq: int = 0, injected: bool | None = None) -> Any:
        if injected is not None:
            self.pub_cmd.publish(self.ExplorationCommand(seq=seq, action=action,
                                                         injected=injected, policy='test'))
        result = self.sim.step(action)
        return self.publish_frame(action, result.success, seq)

    def publish_frame(self, action: str, success: bool, seq: int, rgb: Any = None) -> Any:
        from amslam_common.conversions import to_image_msg

        stamp = self.stamp()
        obs = self.sim.observe()
        for name, array, encoding in (('depth', obs.depth, '32FC1'),
                                      ('ids', obs.instance_ids, '32SC1'),
                                      ('rgb', obs.rgb if rgb is None else rgb, 'rgb8')):
            msg = to_image_msg(array, encoding)
            msg.header.stamp = stamp
            self.pub[name].publish(msg)
        s = self.sim.state
        state = self.AgentState(x=s.x, y=s.y, rotation=s.rotation_deg, horizon=s.horizon_deg,
                                step_count=s.step_count, last_action=action,
                                last_action_success=success, command_seq=seq)
        state.header.stamp = stamp
        self.pub_state.publish(state)
        return state


@pytest.fixture(scope='module')
def graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Peer, Any, Path]]:
    logs = tmp_path_factory.mktemp('mapping_node')
    with node_process(logs, 'amslam_mapping', 'mapping_node') as process:
        peer = Peer('mapping_test')
        try:
            wait_for(lambda: services_up(peer, ['/amslam/mapping/reset'])
                     or alive_or_log(process, logs, 'mapping_node') == 'dead', 40,
                     'mapping_node service')
            assert not alive_or_log(process, logs, 'mapping_node')
            yield peer, process, logs
        finally:
            peer.close()


def _recorders(peer: Peer) -> dict[str, list[Any]]:
    from nav_msgs.msg import OccupancyGrid

    from amslam_msgs.msg import ExploredArea, SemanticMap, SmallObjectObservations

    return {'map': peer.recorder(SemanticMap, '/amslam/semantic_map', latched=True),
            'grid': peer.recorder(OccupancyGrid, '/map', latched=True),
            'explored': peer.recorder(ExploredArea, '/amslam/explored_area', latched=True),
            'objects': peer.recorder(SmallObjectObservations, '/amslam/small_objects',
                                     latched=True)}


def _with_stamp(records: list[Any], stamp: Any) -> Any:
    return next((m for m in reversed(records) if m.header.stamp == stamp), None)


def test_frames_to_maps_match_the_pipeline_in_process(graph) -> None:
    from std_srvs.srv import Trigger

    from amslam_common.map_frame import WorldPose, world_to_map
    from amslam_mapping.detector import OracleDetector
    from amslam_mapping.local_predictor import OracleLocalPredictor
    from amslam_mapping.map_messages import explored_from_msg, semantic_map_from_msg
    from amslam_mapping.observations import CameraFrame
    from amslam_mapping.pipeline import MappingPipeline

    peer, process, logs = graph
    rec = _recorders(peer)
    assert peer.call(Trigger, '/amslam/mapping/reset', Trigger.Request()).success
    src = FrameSource(peer)
    wait_for(lambda: src.pub_state.get_subscription_count() > 0, 10, 'mapping subscription')
    states = [src.reset()]
    plan = [('LookDown', 1, True), ('LookUp', 2, True), ('LookUp', 3, True),
            ('RotateRight', 4, False), ('LookDown', 5, True), ('LookDown', 6, True),
            ('MoveAhead', 7, False), ('LookUp', 7, None),   # a /sim/step frame after seq 7
            ('RotateLeft', 8, None)]  # a /sim/step frame after a Stop (seq 8): not a policy step
    src.pub_cmd.publish(src.ExplorationCommand(seq=8, action='Stop', injected=False))
    for action, seq, injected in plan:
        states.append(src.step(action, seq, injected))
    last = states[-1].header.stamp
    wait_for(lambda: _with_stamp(rec['map'], last) and _with_stamp(rec['explored'], last)
             and _with_stamp(rec['grid'], last) and _with_stamp(rec['objects'], last), 20,
             'maps of the last frame')
    assert not alive_or_log(process, logs, 'mapping_node')
    # the same frames through the pipeline in this process
    table = src.table()
    ref = MappingPipeline(OracleLocalPredictor(table, fill_blind_rows=1), OracleDetector(table))
    procedural.start_layout(src.sim, 'kitchen', 0)
    start = WorldPose(states[0].x, states[0].y, states[0].rotation)
    compared = 0
    for state, step in zip(states, [None, *plan], strict=True):
        if step is not None:
            src.sim.step(step[0])
        obs = src.sim.observe()
        world = WorldPose(state.x, state.y, state.rotation)
        pose = world_to_map(world, start)
        ref.observe(CameraFrame(state.horizon, obs.rgb, obs.depth, obs.instance_ids), pose)
        if step is None or step[2] is False:
            ref.mark_explored(pose)
        else:
            ref.explored.set_pose(pose)
        msg = _with_stamp(rec['map'], state.header.stamp)
        if msg is not None:  # latched depth 1: a slow reader may see only the newest maps
            compared += 1
            got = semantic_map_from_msg(msg)
            assert np.array_equal(got.confidences, ref.current_map().confidences)
    assert compared >= 1  # the last one at least
    explored, pose = explored_from_msg(_with_stamp(rec['explored'], last))
    assert pose == (18, 19, 0)            # MoveAhead after RotateRight (to the right), RotateLeft
    assert np.array_equal(explored.allocentric(), ref.explored.allocentric())
    grid = np.array(_with_stamp(rec['grid'], last).data, dtype=np.int8).reshape(37, 37)[::-1]
    assert (grid == -1).sum() > 37 * 37 // 2             # most of the map is still unknown
    nav = ref.current_map().navigable()
    assert np.array_equal(grid == 0, nav)
    seen = {o.object_type for o in _with_stamp(rec['objects'], last).observations}
    assert seen == set(ref.store.seen_types()) and seen


def test_frames_without_a_start_are_skipped_and_bad_frames_do_not_stop_it(graph) -> None:
    from std_srvs.srv import Trigger

    peer, process, logs = graph
    rec = _recorders(peer)
    src = FrameSource(peer)
    wait_for(lambda: src.pub_state.get_subscription_count() > 0, 10, 'mapping subscription')
    src.reset()
    reply = peer.call(Trigger, '/amslam/mapping/reset', Trigger.Request())
    assert reply.success and 'step_count 0' in reply.message
    mid = src.step('RotateLeft')                       # step 1: no episode start since reset
    bad = src.reset(rgb=np.zeros((10, 10, 3), np.uint8))   # rgb and depth sizes differ
    good = src.reset()
    wait_for(lambda: _with_stamp(rec['map'], good.header.stamp), 20, 'map after a bad frame')
    assert _with_stamp(rec['map'], mid.header.stamp) is None
    assert _with_stamp(rec['map'], bad.header.stamp) is None
    assert peer.call(Trigger, '/amslam/mapping/reset', Trigger.Request()).success
    assert not alive_or_log(process, logs, 'mapping_node')
    log = (logs / 'mapping_node.log').read_text()
    assert 'image sizes differ' in log and 'are skipped' in log


def test_a_frame_that_overtakes_its_command_waits_for_it(graph) -> None:
    """Topics are not ordered among each other: the frame answering command 1 arrives first;
    it is marked explored (a policy step) once the command is there, not skipped (the waiting
    itself is tested deterministically in tests/mapping/test_frame_sync.py)."""
    from std_srvs.srv import Trigger

    from amslam_mapping.map_messages import explored_from_msg

    peer, process, logs = graph
    rec = _recorders(peer)
    assert peer.call(Trigger, '/amslam/mapping/reset', Trigger.Request()).success
    src = FrameSource(peer)
    wait_for(lambda: src.pub_state.get_subscription_count() > 0, 10, 'mapping subscription')
    src.reset()
    first = src.step('MoveAhead', 1)                      # the frame, without its command yet
    peer.delivered(src.pub_state, *src.pub.values())
    assert _with_stamp(rec['explored'], first.header.stamp) is None   # it waits
    src.pub_cmd.publish(src.ExplorationCommand(seq=1, action='MoveAhead', injected=False))
    wait_for(lambda: _with_stamp(rec['explored'], first.header.stamp), 10, 'the frame')
    explored, pose = explored_from_msg(_with_stamp(rec['explored'], first.header.stamp))
    assert pose == (17, 18, 0)
    assert explored.allocentric()[13, 18] == 1          # 4 cells ahead: marked by this frame
    assert not alive_or_log(process, logs, 'mapping_node')
