"""Per-process resident memory and open file descriptors (from /proc), and their growth.

An evaluation samples every node when its graph is ready, after the worker's first episode (the
simulator has read its data, every cache is warm) and at the end; summary.json keeps the samples
and the growth from the first episode to the end (``growth_pct``), which is what a leak shows.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

PROC = Path('/proc')


@dataclass(frozen=True)
class Sample:
    """One process at one moment: resident set size (kB) and open file descriptors."""

    rss_kb: int
    fds: int


def sample(pid: int, proc: Path = PROC) -> Sample | None:
    """The process's VmRSS and number of open fds; None when it is gone."""
    try:
        status = (proc / str(pid) / 'status').read_text()
        fds = len(os.listdir(proc / str(pid) / 'fd'))
    except OSError:
        return None
    for line in status.splitlines():
        if line.startswith('VmRSS:'):
            return Sample(int(line.split()[1]), fds)
    return None  # a zombie has no VmRSS


def alive(pid: int, proc: Path = PROC) -> bool:
    """True while the process exists and is not a zombie."""
    try:
        stat = (proc / str(pid) / 'stat').read_text()
    except OSError:
        return False
    return stat.rsplit(')', 1)[1].split()[0] != 'Z'


def left_behind(pids: Iterable[int], proc: Path = PROC) -> list[int]:
    """The pids of ``pids`` still alive."""
    return sorted(p for p in set(pids) if alive(p, proc))


def growth_pct(first: int, last: int) -> float:
    """Growth from ``first`` to ``last`` in percent (0 when ``first`` is 0 and nothing grew)."""
    if first <= 0:
        return 0.0 if last <= first else 100.0
    return round(100.0 * (last - first) / first, 2)


class ResourceLog:
    """Samples of every node process, by node name and process incarnation (a restarted node
    is a new process and starts a new record)."""

    def __init__(self) -> None:
        self.records: dict[str, list[dict[str, Any]]] = {}

    def take(self, moment: str, pids: Mapping[str, int], proc: Path = PROC) -> None:
        """Record ``moment`` (for example 'ready', 'first_episode', 'end') for every node."""
        for name, pid in pids.items():
            runs = self.records.setdefault(name, [])
            if not runs or runs[-1]['pid'] != pid:
                runs.append({'pid': pid})
            found = sample(pid, proc)
            if found is not None:
                runs[-1][moment] = asdict(found)

    def take_missing(self, moment: str, pids: Mapping[str, int], proc: Path = PROC) -> None:
        """Record ``moment`` for the processes that do not have it yet (a restarted node's
        first episode)."""
        missing = {name: pid for name, pid in pids.items()
                   if not self.records.get(name) or self.records[name][-1]['pid'] != pid
                   or moment not in self.records[name][-1]}
        self.take(moment, missing, proc)

    def count_episode(self, pids: Mapping[str, int], proc: Path = PROC) -> None:
        """One more episode for every node process, and its RSS after it (``rss_kb_series``:
        whether memory levels off or keeps growing)."""
        for name, pid in pids.items():
            runs = self.records.get(name)
            if runs and runs[-1]['pid'] == pid:
                runs[-1]['episodes'] = runs[-1].get('episodes', 0) + 1
                found = sample(pid, proc)
                if found is not None:
                    runs[-1].setdefault('rss_kb_series', []).append(found.rss_kb)

    def report(self) -> dict[str, Any]:
        """Every record with its growth from 'first_episode' (else 'ready') to 'end'."""
        out: dict[str, Any] = {}
        for name, runs in self.records.items():
            out[name] = [dict(run, **_growth(run)) for run in runs]
        return out


def _growth(run: Mapping[str, Any]) -> dict[str, Any]:
    """Growth from the first episode to the end, and over the second half of the episodes
    (``rss_second_half``: a cache that fills levels off there, a leak does not)."""
    base = run.get('first_episode') or run.get('ready')
    end = run.get('end')
    if base is None or end is None:
        return {}
    growth: dict[str, Any] = {'rss': growth_pct(base['rss_kb'], end['rss_kb']),
                              'fds': growth_pct(base['fds'], end['fds'])}
    series = run.get('rss_kb_series', [])
    if len(series) >= 4:
        growth['rss_second_half'] = growth_pct(series[len(series) // 2 - 1], series[-1])
    return {'growth_pct': growth}


def worst_growth(reports: Iterable[Mapping[str, Any]], min_episodes: int = 1) -> dict[str, Any]:
    """The largest RSS and fd growth over every node of every worker's report, with the node
    it was found on; only records that ran at least ``min_episodes`` episodes count."""
    worst: dict[str, Any] = {'rss_pct': 0.0, 'rss_node': None, 'fds_pct': 0.0, 'fds_node': None}
    for report in reports:
        for name, runs in report.items():
            for run in runs:
                growth = run.get('growth_pct')
                if growth is None or run.get('episodes', 0) < min_episodes:
                    continue
                for key in ('rss', 'fds'):
                    if growth[key] > worst[f'{key}_pct'] or worst[f'{key}_node'] is None:
                        worst[f'{key}_pct'], worst[f'{key}_node'] = growth[key], name
    return worst
