"""Reading ALFRED's trajectories for training and evaluating the parsers and the task reader:
splits by name, or any ``.jsonl.gz`` file.

Splits go through ``amslam_sim.alfred.data`` (which holds the held-out floor plans out of
``alfred_train``; :func:`constants` and :func:`held_out_floor_plans` pass its answers on, so the
command lines reach the simulator's data reader through this module only). ``--data FILE`` reads
a file in the same format directly. ``first_trajectories`` reads only the first few trajectories
of a split, skipping the JSON parse of the lines it does not need, for fast tests. The hashes
(``file_sha256``, ``examples_sha256``) are in :mod:`.hashing`.
"""

from __future__ import annotations

import gzip
import json
import re
from collections.abc import Iterator
from functools import lru_cache
from pathlib import Path
from typing import Any

from amslam_sim.alfred import data as alfred_data

from .hashing import file_sha256

Trajectory = dict[str, Any]
_FLOOR_PLAN = re.compile(r'"floor_plan"\s*:\s*"([^"]+)"')


def iter_file(path: str | Path) -> Iterator[Trajectory]:
    """Trajectories of a ``.jsonl.gz`` (or plain ``.jsonl``) file, one per non-empty line."""
    path = Path(path)
    opener = gzip.open if path.name.endswith('.gz') else open
    with opener(path, 'rt', encoding='utf-8') as stream:
        for line in stream:
            if line.strip():
                yield json.loads(line)


@lru_cache(maxsize=4)
def load_file(path: str) -> tuple[Trajectory, ...]:
    """All trajectories of a data file, cached."""
    return tuple(iter_file(path))


def load(split: str | None = None, data: str | Path | None = None,
         directory: str | None = None) -> tuple[Trajectory, ...]:
    """Trajectories of an ALFRED split name or of a data file (exactly one of the two)."""
    if (split is None) == (data is None):
        raise ValueError('give exactly one of split and data')
    if data is not None:
        return load_file(str(Path(data).resolve()))
    return alfred_data.load_split(split, directory)


def first_trajectories(split: str, count: int, directory: str | None = None
                       ) -> tuple[Trajectory, ...]:
    """The first ``count`` trajectories of a split in file order (same as ``load(split)[:count]``).

    For the splits drawn from train.jsonl.gz, lines of the wrong floor plans are recognised by a
    regular expression before being parsed; each kept line is checked again after parsing.
    """
    name = split[len(alfred_data.SPLIT_PREFIX):]
    if name not in ('train', 'dev_unseen'):
        return load(split=split, directory=directory)[:count]
    held_out = alfred_data.held_out_floor_plans(directory)
    want_held_out = name == 'dev_unseen'
    out: list[Trajectory] = []
    path = alfred_data.data_dir(directory) / 'train.jsonl.gz'
    with gzip.open(path, 'rt', encoding='utf-8') as stream:
        for line in stream:
            if len(out) >= count:
                break
            match = _FLOOR_PLAN.search(line)
            if match and (match.group(1) in held_out) != want_held_out:
                continue
            if not line.strip():
                continue
            traj = json.loads(line)
            if (traj['scene']['floor_plan'] in held_out) == want_held_out:
                out.append(traj)
    return tuple(out)


def source_description(split: str | None, data: str | Path | None,
                       directory: str | None = None) -> dict[str, str]:
    """Which file a split or data file comes from, with its hash (for sidecars and reports)."""
    if data is not None:
        path = Path(data).resolve()
    else:
        name = (split or '')[len(alfred_data.SPLIT_PREFIX):]
        file = 'train' if name in ('train', 'dev_unseen') else name
        path = alfred_data.data_dir(directory) / f'{file}.jsonl.gz'
    return {'file': str(path), 'sha256': file_sha256(path)}


def constants(directory: str | None = None) -> dict[str, Any]:
    """ALFRED's object lists and tables (constants.json)."""
    return alfred_data.constants(directory)


def held_out_floor_plans(directory: str | None = None) -> frozenset[str]:
    """The four train floor plans reserved as the unseen-scene development split."""
    return alfred_data.held_out_floor_plans(directory)
