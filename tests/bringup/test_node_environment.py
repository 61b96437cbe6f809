"""The environment every node process of a graph gets: loopback DDS and glibc's malloc settings
(docs/evaluation.md, endurance), the latter only where the caller's environment has none."""

from __future__ import annotations

from pathlib import Path

import pytest

from amslam_bringup.launcher import NODE_MALLOC, GraphLauncher


def test_nodes_get_the_malloc_settings(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for key in NODE_MALLOC:
        monkeypatch.delenv(key, raising=False)
    env = GraphLauncher(tmp_path, domain_id=7).env
    assert {k: env[k] for k in NODE_MALLOC} == NODE_MALLOC
    assert env['ROS_DOMAIN_ID'] == '7'


def test_the_callers_own_malloc_settings_win(tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv('MALLOC_ARENA_MAX', '4')
    monkeypatch.delenv('MALLOC_MMAP_THRESHOLD_', raising=False)
    env = GraphLauncher(tmp_path, domain_id=7).env
    assert env['MALLOC_ARENA_MAX'] == '4'
    assert env['MALLOC_MMAP_THRESHOLD_'] == NODE_MALLOC['MALLOC_MMAP_THRESHOLD_']
