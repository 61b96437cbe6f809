"""The ros2 command against real processes on loopback."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.support.processes import REPO, ros2, running, wait_until

pytestmark = pytest.mark.graph


@pytest.fixture(scope='module')
def talker(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    log = tmp_path_factory.mktemp('talker') / 'talker.log'
    with running([sys.executable, str(REPO / 'tests/support/talker.py')], log) as process:
        assert wait_until(lambda: '/test/image' in ros2('topic', 'list').stdout, 30), \
            log.read_text()
        assert process.poll() is None
        yield


def test_topic_list_shows_types(talker: None) -> None:
    out = ros2('topic', 'list', '-t').stdout
    assert '/test/image [sensor_msgs/msg/Image]' in out
    assert '/test/agent_state [amslam_msgs/msg/AgentState]' in out


def test_echo_once_prints_latched_message_as_yaml(talker: None) -> None:
    result = ros2('topic', 'echo', '/test/agent_state', '--once')
    assert result.returncode == 0, result.stderr
    assert 'x: 1.25' in result.stdout
    assert 'held_object_type: Apple' in result.stdout
    assert result.stdout.rstrip().endswith('---')


def test_echo_field_and_abbreviated_arrays(talker: None) -> None:
    field = ros2('topic', 'echo', '/test/agent_state', '--once', '--field', 'rotation')
    assert field.stdout.splitlines()[0] == '90'
    image = ros2('topic', 'echo', '/test/image', '--once')
    assert "data: '<sequence type: uint8, length: 270000>'" in image.stdout
    assert 'encoding: rgb8' in image.stdout
    bad = ros2('topic', 'echo', '/test/agent_state', '--once', '--field', 'nope')
    assert bad.returncode != 0 and 'nope' in bad.stderr


def test_node_list_and_info(talker: None) -> None:
    assert '/talker' in ros2('node', 'list').stdout.split()
    info = ros2('node', 'info', '/talker').stdout
    assert '/test/image: sensor_msgs/msg/Image' in info
    assert '/test/set_bool: std_srvs/srv/SetBool' in info


def test_topic_info_and_hz(talker: None) -> None:
    info = ros2('topic', 'info', '/test/agent_state', '-v').stdout
    assert 'Publisher count: 1' in info and 'Durability: TRANSIENT_LOCAL' in info
    hz = ros2('topic', 'hz', '/test/image', '--duration', '2.5')
    rates = [float(line.split()[-1]) for line in hz.stdout.splitlines()
             if line.startswith('average rate')]
    assert rates and all(10 < r < 30 for r in rates), hz.stdout


def test_service_list_and_call(talker: None) -> None:
    listing = ros2('service', 'list', '-t').stdout
    assert '/test/set_bool [std_srvs/srv/SetBool]' in listing
    yes = ros2('service', 'call', '/test/set_bool', 'std_srvs/srv/SetBool', '{data: true}')
    assert yes.returncode == 0 and "success=True, message='yes'" in yes.stdout
    no = ros2('service', 'call', '/test/set_bool', 'std_srvs/srv/SetBool', '{data: false}')
    assert 'success=False' in no.stdout
    bad = ros2('service', 'call', '/test/set_bool', 'std_srvs/srv/SetBool', '{nope: 1}')
    assert bad.returncode != 0 and "no field 'nope'" in bad.stderr


def test_interface_show_expands_nested_types() -> None:
    out = ros2('interface', 'show', 'amslam_msgs/srv/Step').stdout
    lines = out.splitlines()
    assert 'string action' in lines and '---' in lines
    assert '\tuint32 height' in lines  # sensor_msgs/Image expanded one level in
    assert '\t\tbuiltin_interfaces/Time stamp' in lines


@pytest.mark.parametrize('args, message', [
    (('frobnicate',), 'invalid choice'),
    (('interface', 'show', 'amslam_msgs/msg/NoSuchThing'), 'Could not find'),
    (('interface', 'show', 'not a type'), 'invalid'),
    (('run', 'no_such_package', 'x'), "Package 'no_such_package' not found"),
    (('run', 'amslam_sim', 'no_such_node'), 'No executable found'),
    (('topic', 'echo', '/no/such/topic', '--once', '--timeout', '1'),
     'Could not determine the type'),
])
def test_errors_are_ros2cli_like(args: tuple[str, ...], message: str) -> None:
    result = ros2(*args)
    assert result.returncode != 0
    assert message in result.stderr


def test_run_finds_colcon_style_executables(tmp_path: Path) -> None:
    exe = tmp_path / 'lib' / 'demo_pkg' / 'hello'
    exe.parent.mkdir(parents=True)
    exe.write_text('#!/bin/sh\necho "hello $*"\n')
    exe.chmod(0o755)
    import os
    import subprocess

    env = dict(os.environ, AMENT_PREFIX_PATH=str(tmp_path))
    out = subprocess.run([sys.executable, '-m', 'amslam_ros2cli.cli', 'run', 'demo_pkg', 'hello',
                          'a', 'b'], capture_output=True, text=True, env=env, timeout=30)
    assert out.stdout.strip() == 'hello a b', out.stderr
