"""ros2 param and ros2 service call against a real peer process on loopback."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator

import pytest
import yaml

from tests.support.processes import REPO, ros2, running, wait_until

pytestmark = pytest.mark.graph
PEER = '/param_peer'


@pytest.fixture(scope='module')
def peer(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    log = tmp_path_factory.mktemp('peer') / 'peer.log'
    argv = [sys.executable, str(REPO / 'tests/ros2cli/peer.py'), '--slow-s', '3']
    with running(argv, log) as process:
        assert wait_until(lambda: ros2('param', 'list', PEER).returncode == 0, 30), \
            log.read_text()
        assert process.poll() is None
        yield


def test_list_shows_the_declared_names_sorted(peer: None) -> None:
    out = ros2('param', 'list', PEER).stdout.splitlines()
    assert [line for line in out if line.strip() in ('count', 'frozen', 'rate')] == [
        '  count', '  frozen', '  rate']
    assert '  planner.map_wait_s' in out
    everyone = ros2('param', 'list', '--param-type').stdout.splitlines()
    assert f'{PEER}:' in everyone
    assert '  rate (type: double)' in everyone


def test_get_prints_the_typed_value(peer: None) -> None:
    assert ros2('param', 'get', PEER, 'local_predictor').stdout == 'String value is: oracle\n'
    assert ros2('param', 'get', 'param_peer', 'names').stdout == "String values are: ['a', 'b']\n"
    assert ros2('param', 'get', PEER, 'count', '--hide-type').stdout == '3\n'
    missing = ros2('param', 'get', PEER, 'nope')
    assert missing.returncode == 1 and 'Parameter not set' in missing.stderr


def test_set_changes_a_value_and_refuses_with_the_nodes_reason(peer: None) -> None:
    ok = ros2('param', 'set', PEER, 'count', '7')
    assert (ok.returncode, ok.stdout) == (0, 'Set parameter successful\n')
    assert ros2('param', 'get', PEER, 'count').stdout == 'Integer value is: 7\n'
    frozen = ros2('param', 'set', PEER, 'frozen', 'other')
    assert frozen.returncode == 1
    assert 'Setting parameter failed: Trying to set a read-only parameter: frozen.' in \
        frozen.stderr
    out_of_range = ros2('param', 'set', PEER, 'rate', '2.0')
    assert out_of_range.returncode == 1 and 'out of range' in out_of_range.stderr
    wrong_type = ros2('param', 'set', PEER, 'count', 'many')
    assert wrong_type.returncode == 1 and 'Wrong parameter type' in wrong_type.stderr
    assert ros2('param', 'get', PEER, 'frozen').stdout == 'String value is: fixed\n'


def test_describe_shows_description_range_and_read_only(peer: None) -> None:
    out = ros2('param', 'describe', PEER, 'rate', 'frozen').stdout.splitlines()
    assert out[:6] == ['Parameter name: rate', '  Type: double',
                       '  Description: how often, per step', '  Constraints:',
                       '    Min value: 0.0', '    Max value: 1.0']
    assert out[6:] == ['Parameter name: frozen', '  Type: string', '  Constraints:',
                       '    Read only: true']
    bad = ros2('param', 'describe', PEER, 'nope')
    assert bad.returncode == 1 and 'nope' in bad.stderr


def test_dump_prints_a_ros_parameters_file(peer: None) -> None:
    out = ros2('param', 'dump', PEER).stdout
    assert out.startswith(f'{PEER}:\n  ros__parameters:\n')
    values = yaml.safe_load(out)[PEER]['ros__parameters']
    assert values['local_predictor'] == 'oracle'
    assert values['planner'] == {'map_wait_s': 2.0}
    assert values['frozen'] == 'fixed'


def test_unknown_node_is_reported(peer: None) -> None:
    for args in (('get', '/no_such_node', 'x'), ('list', '/no_such_node'),
                 ('dump', '/no_such_node')):
        result = ros2('param', *args, '--timeout', '0.5')
        assert result.returncode == 1 and 'Node not found' in result.stderr


def test_service_call_waits_for_a_slow_answer_and_honours_timeout(peer: None) -> None:
    start = time.monotonic()
    slow = ros2('service', 'call', '/peer/slow', 'std_srvs/srv/Trigger')
    assert slow.returncode == 0, slow.stderr
    assert "message='answered after 3 s'" in slow.stdout
    assert time.monotonic() - start >= 3.0
    # --timeout bounds each wait: discovery (well under 2 s on loopback), then the answer
    cut = ros2('service', 'call', '/peer/slow', 'std_srvs/srv/Trigger', '--timeout', '2')
    assert cut.returncode == 1 and 'no response from /peer/slow within 2 s' in cut.stderr
    absent = ros2('service', 'call', '/peer/absent', 'std_srvs/srv/Trigger', '--timeout', '0.5')
    assert absent.returncode == 1 and 'not available after 0.5 s' in absent.stderr
