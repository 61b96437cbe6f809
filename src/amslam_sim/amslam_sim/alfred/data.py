"""Where ALFRED's public task data lives, and how to read it.

The data is never part of the project: it is read from a directory given explicitly, or by the
environment variable ``AMSLAM_ALFRED_DATA``, or found at ``<repo>/data/alfred`` or
``<repo>/../shared/data/alfred``. See ``docs/conventions.md``.

Split names: ``alfred_train`` (ALFRED's train minus the held-out floor plans of ``splits.json``),
``alfred_dev_unseen`` (those floor plans only), ``alfred_valid_seen``, and ``alfred_<name>`` for any
further ``<name>.jsonl.gz`` dropped into the directory.
"""

from __future__ import annotations

import gzip
import json
import os
from collections.abc import Iterator
from functools import lru_cache
from pathlib import Path
from typing import Any

ENV_VAR = 'AMSLAM_ALFRED_DATA'
SPLIT_PREFIX = 'alfred_'

Trajectory = dict[str, Any]


class AlfredDataError(RuntimeError):
    """The data directory is missing or a split does not exist in it."""


def _repo_root() -> Path:
    # src/amslam_sim/amslam_sim/alfred/data.py: the repository root is four folders up.
    return Path(__file__).resolve().parents[4]


def candidate_dirs() -> list[Path]:
    """The places searched, in order, when no directory is given."""
    found: list[Path] = []
    if os.environ.get(ENV_VAR):
        found.append(Path(os.environ[ENV_VAR]).expanduser())
    root = _repo_root()
    found += [root / 'data' / 'alfred', root.parent / 'shared' / 'data' / 'alfred']
    return found


def data_dir(explicit: str | os.PathLike[str] | None = None) -> Path:
    """The ALFRED data directory; raises AlfredDataError naming what was searched."""
    if explicit is not None:
        path = Path(explicit).expanduser()
        if not (path / 'constants.json').is_file():
            raise AlfredDataError(f'{path} is not an ALFRED data directory (no constants.json)')
        return path
    for path in candidate_dirs():
        if (path / 'constants.json').is_file():
            return path
    searched = ', '.join(str(p) for p in candidate_dirs())
    raise AlfredDataError(
        f'no ALFRED data directory found (searched {searched}); set {ENV_VAR} to the folder '
        'holding constants.json, train.jsonl.gz and layouts/, or build it from an ALFRED download '
        'with python -m amslam_sim.alfred.convert'
    )


def has_data() -> bool:
    """True when a data directory can be found (tests skip otherwise)."""
    try:
        data_dir()
    except AlfredDataError:
        return False
    return True


@lru_cache(maxsize=4)
def constants(directory: str | None = None) -> dict[str, Any]:
    """ALFRED's object lists and tables (constants.json)."""
    return json.loads((data_dir(directory) / 'constants.json').read_text())


def held_out_floor_plans(directory: str | None = None) -> frozenset[str]:
    """The four train floor plans reserved as the unseen-scene development split."""
    path = data_dir(directory) / 'splits.json'
    return frozenset(json.loads(path.read_text())['dev_unseen_floor_plans'])


def split_names(directory: str | None = None) -> list[str]:
    """Every split name available in the data directory."""
    root = data_dir(directory)
    names = {SPLIT_PREFIX + p.name[: -len('.jsonl.gz')] for p in root.glob('*.jsonl.gz')}
    if SPLIT_PREFIX + 'train' in names:
        names.add(SPLIT_PREFIX + 'dev_unseen')
    return sorted(names)


def _split_source(split: str, directory: str | None) -> tuple[Path, str]:
    """(file, filter) for a split name; filter is 'all', 'train' or 'dev_unseen'."""
    if not split.startswith(SPLIT_PREFIX):
        raise AlfredDataError(f"unknown ALFRED split '{split}': names start with '{SPLIT_PREFIX}'")
    name = split[len(SPLIT_PREFIX):]
    root = data_dir(directory)
    if name in ('train', 'dev_unseen'):
        return root / 'train.jsonl.gz', name
    path = root / f'{name}.jsonl.gz'
    if not path.is_file():
        known = ', '.join(split_names(directory))
        raise AlfredDataError(f"unknown ALFRED split '{split}' (known: {known})")
    return path, 'all'


def iter_trajectories(split: str, directory: str | None = None) -> Iterator[Trajectory]:
    """Trajectories of a split in file order (one dict per line of its .jsonl.gz)."""
    path, which = _split_source(split, directory)
    held_out = held_out_floor_plans(directory) if which != 'all' else frozenset()
    with gzip.open(path, 'rt', encoding='utf-8') as stream:
        for line in stream:
            if not line.strip():
                continue
            traj = json.loads(line)
            in_held_out = traj['scene']['floor_plan'] in held_out
            if which == 'train' and in_held_out:
                continue
            if which == 'dev_unseen' and not in_held_out:
                continue
            yield traj


@lru_cache(maxsize=8)
def load_split(split: str, directory: str | None = None) -> tuple[Trajectory, ...]:
    """All trajectories of a split, cached (alfred_train is about 6,500 of them)."""
    return tuple(iter_trajectories(split, directory))
