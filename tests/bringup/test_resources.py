"""RSS and open fds from /proc, their growth, and processes left behind."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from amslam_bringup.resources import (
    ResourceLog,
    alive,
    growth_pct,
    left_behind,
    sample,
    worst_growth,
)


def fake_proc(root: Path, pid: int, rss_kb: int, fds: int) -> None:
    folder = root / str(pid)
    (folder / 'fd').mkdir(parents=True, exist_ok=True)
    for old in (folder / 'fd').iterdir():
        old.unlink()
    for fd in range(fds):
        (folder / 'fd' / str(fd)).touch()
    (folder / 'status').write_text(f'Name:\tx\nVmRSS:\t   {rss_kb} kB\n')
    (folder / 'stat').write_text(f'{pid} (x y) S 1 2 3\n')


def test_this_process_has_memory_and_descriptors() -> None:
    found = sample(os.getpid())
    assert found is not None and found.rss_kb > 0 and found.fds >= 3
    assert alive(os.getpid())


def test_a_finished_process_is_gone() -> None:
    child = subprocess.Popen([sys.executable, '-c', 'pass'])
    child.wait()
    assert not alive(child.pid) and sample(child.pid) is None
    assert left_behind([child.pid, os.getpid()]) == [os.getpid()]


@pytest.mark.parametrize('first, last, pct', [(100, 110, 10.0), (200, 190, -5.0), (0, 0, 0.0)])
def test_growth_in_percent(first: int, last: int, pct: float) -> None:
    assert growth_pct(first, last) == pct


def test_growth_is_from_the_first_episode_to_the_end_per_process(tmp_path: Path) -> None:
    log = ResourceLog()
    fake_proc(tmp_path, 11, 50_000, 10)
    log.take('ready', {'sim_node': 11}, tmp_path)
    fake_proc(tmp_path, 11, 100_000, 12)
    log.count_episode({'sim_node': 11})
    log.take_missing('first_episode', {'sim_node': 11}, tmp_path)
    fake_proc(tmp_path, 11, 104_000, 12)
    log.count_episode({'sim_node': 11})
    log.take_missing('first_episode', {'sim_node': 11}, tmp_path)   # already there: kept
    fake_proc(tmp_path, 12, 90_000, 12)                             # restarted: a new record
    log.take('ready', {'sim_node': 12}, tmp_path)
    log.take('end', {'sim_node': 12}, tmp_path)
    report = log.report()['sim_node']
    assert [r['pid'] for r in report] == [11, 12]
    assert report[0]['first_episode'] == {'rss_kb': 100_000, 'fds': 12}
    assert report[0]['episodes'] == 2 and 'growth_pct' not in report[0]   # no end sample
    assert report[1]['growth_pct'] == {'rss': 0.0, 'fds': 0.0}


def test_the_worst_growth_names_its_node() -> None:
    reports = [{'a': [{'pid': 1, 'episodes': 5, 'growth_pct': {'rss': 3.0, 'fds': 0.0}}]},
               {'b': [{'pid': 2, 'episodes': 5, 'growth_pct': {'rss': 7.5, 'fds': 1.0}}],
                'c': [{'pid': 3, 'episodes': 0, 'growth_pct': {'rss': 50.0, 'fds': 9.0}}]}]
    worst = worst_growth(reports)
    assert (worst['rss_pct'], worst['rss_node']) == (7.5, 'b')
    assert (worst['fds_pct'], worst['fds_node']) == (1.0, 'b')


def test_the_rss_after_every_episode_shows_whether_it_levels_off(tmp_path: Path) -> None:
    log = ResourceLog()
    fake_proc(tmp_path, 21, 100, 4)
    log.take('ready', {'mapping_node': 21}, tmp_path)
    for rss in (200, 300, 320, 330, 330, 331):
        fake_proc(tmp_path, 21, rss, 4)
        log.count_episode({'mapping_node': 21}, tmp_path)
        log.take_missing('first_episode', {'mapping_node': 21}, tmp_path)
    log.take('end', {'mapping_node': 21}, tmp_path)
    run = log.report()['mapping_node'][0]
    assert run['rss_kb_series'] == [200, 300, 320, 330, 330, 331]
    assert run['growth_pct']['rss'] == 65.5                  # from the first episode
    assert run['growth_pct']['rss_second_half'] == 3.44      # 320 -> 331: levelled off
