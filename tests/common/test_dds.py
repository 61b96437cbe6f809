"""Choosing the Fast DDS profile: loopback by default, documented opt-outs."""

from __future__ import annotations

from pathlib import Path

import pytest

from amslam_common.dds import PROFILE_ENV, chosen_profile, loopback_profile, use_loopback


def test_default_is_the_loopback_profile() -> None:
    env: dict[str, str] = {}
    use_loopback(env, domain_id=17)
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(loopback_profile())
    assert env['FASTDDS_DEFAULT_PROFILES_FILE'] == str(loopback_profile())
    assert env['ROS_DOMAIN_ID'] == '17'
    assert env['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp'


def test_inherited_profile_is_replaced_unless_opted_out(tmp_path: Path) -> None:
    env = {'FASTRTPS_DEFAULT_PROFILES_FILE': '/somewhere/else.xml'}
    use_loopback(env)
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(loopback_profile())
    own = tmp_path / 'mine.xml'
    own.write_text('<dds/>')
    env = {PROFILE_ENV: str(own)}
    use_loopback(env)
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(own)


def test_system_opt_out_leaves_fast_dds_defaults() -> None:
    env = {PROFILE_ENV: 'system'}
    use_loopback(env)
    assert chosen_profile(env) is None
    assert 'FASTRTPS_DEFAULT_PROFILES_FILE' not in env


def test_bad_inputs_are_refused() -> None:
    with pytest.raises(FileNotFoundError, match='no such Fast DDS profile'):
        use_loopback({PROFILE_ENV: '/no/such/profile.xml'})
    with pytest.raises(ValueError, match='ROS_DOMAIN_ID'):
        use_loopback({}, domain_id=500)
