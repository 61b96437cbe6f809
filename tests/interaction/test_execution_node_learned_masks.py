"""execution_node with the learned mask source, as a real process: it subscribes to the camera,
creates no client of an ORACLE service, and loads the shipped segmenter."""

from __future__ import annotations

import pytest

from tests.support.peer import Peer, alive_or_log, node_process, services_up, wait_for

pytestmark = pytest.mark.graph


def test_learned_masks_read_the_camera_and_call_no_oracle(tmp_path) -> None:
    from sensor_msgs.msg import Image

    from amslam_interaction.parts import ORACLE_SERVICES

    service = '/test/execution_learned/run'
    with node_process(tmp_path, 'amslam_interaction', 'execution_node',
                      {'mask_source': 'learned', 'subgoal_source': 'parser'},
                      name='execution_learned',
                      remap={'/amslam/execution/run': service}) as process:
        peer = Peer('execution_learned_test')
        try:
            camera = peer.publisher(Image, '/camera/image_raw')
            wait_for(lambda: services_up(peer, [service])
                     or alive_or_log(process, tmp_path, 'execution_learned'), 60, 'service')
            assert not alive_or_log(process, tmp_path, 'execution_learned')
            wait_for(lambda: camera.get_subscription_count() > 0, 10, 'camera subscription')
            # The ready line is logged after the service is created: wait for it, do not race it.
            log_path = tmp_path / 'execution_learned.log'
            wait_for(lambda: 'execution_node ready' in log_path.read_text(), 20, 'the ready line')
            log = log_path.read_text()
            assert 'mask_source=learned' in log
            calls = log.split('; calls ', 1)[1].splitlines()[0]
            assert not [s for s in ORACLE_SERVICES if s in calls], calls
            clients = wait_for(lambda: peer.node.get_client_names_and_types_by_node(
                'execution_learned_calls', '/'), 10, 'the node\'s clients')
            names = {name for name, _ in clients}
            assert '/sim/step' in names and not names & set(ORACLE_SERVICES), names
        finally:
            peer.close()
