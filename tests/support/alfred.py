"""Marks of the tests that read ALFRED's data (skipped, with the reason, when it is missing), and a
small data directory made from it."""

from __future__ import annotations

import gzip
import json
import shutil
from pathlib import Path

import pytest

from amslam_sim.alfred import data as alfred_data

NEEDS_ALFRED = [
    pytest.mark.data,
    pytest.mark.skipif(not alfred_data.has_data(),
                       reason='no ALFRED data directory (set AMSLAM_ALFRED_DATA)'),
]


def mini_data_dir(tmp: Path, name: str = 'mini', n: int = 2) -> tuple[Path, list[dict]]:
    """A data directory holding only ``<name>.jsonl.gz`` (n valid_seen trajectories)."""
    src = alfred_data.data_dir()
    trajs = list(alfred_data.load_split('alfred_valid_seen')[:n])
    (tmp / 'layouts').mkdir(parents=True)
    shutil.copyfile(src / 'constants.json', tmp / 'constants.json')
    shutil.copyfile(src / 'splits.json', tmp / 'splits.json')
    for fp in {t['scene']['floor_plan'] for t in trajs}:
        for suffix in ('-layout.npy', '-objects.json', '-openable.json'):
            shutil.copyfile(src / 'layouts' / f'{fp}{suffix}', tmp / 'layouts' / f'{fp}{suffix}')
    with gzip.open(tmp / f'{name}.jsonl.gz', 'wt') as out:
        for t in trajs:
            out.write(json.dumps(t) + '\n')
    return tmp, trajs
