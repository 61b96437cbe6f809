"""A disk cache of what :class:`~amslam_sim.alfred.store.AlfredStore` reads from a data directory.

Reading ALFRED's split files (parsing about 160 MB of JSON and collecting every floor plan's
evidence from it) takes 10 to 20 s on this machine, and every simulator process paid it: each
evaluation worker, each test process, the orchestrator itself. The cache keeps the result of one
read (the compressed lines, the trajectory refs and the floor-plan evidence) as one pickle, so
the next process loads it in well under a second.

- **Key**: the data directory's path, the name, size and modification time of every file in it
  and in its ``layouts/``, and the source of the modules that turn the data into a store (so a
  change of the evidence code is a new key, never a stale store).
- **Where**: ``$AMSLAM_CACHE_DIR`` or ``$XDG_CACHE_HOME/amslam`` or ``~/.cache/amslam``, under
  ``alfred_store/``. ``AMSLAM_ALFRED_CACHE=0`` turns the cache off.
- **Safe**: an entry is written to a temporary file and renamed; a lock file makes the processes
  that start together build it once (the others wait, then load it); an entry that cannot be read
  is rebuilt; a cache directory that cannot be written only costs the time (a warning).
- **Bounded**: at most :data:`MAX_ENTRIES` entries are kept (the least recently used go).

The cache holds only what the data directory already holds, in the same process-private form;
it is never committed (it lives outside the repository).
"""

from __future__ import annotations

import fcntl
import hashlib
import logging
import os
import pickle
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TypeVar

LOG = logging.getLogger(__name__)
CACHE_DIR_ENV = 'AMSLAM_CACHE_DIR'
ENABLE_ENV = 'AMSLAM_ALFRED_CACHE'
FORMAT = 1  # bump when the pickled layout changes
MAX_ENTRIES = 6
SUBDIR = 'alfred_store'

T = TypeVar('T')


def enabled() -> bool:
    return os.environ.get(ENABLE_ENV, '1').strip().lower() not in ('0', 'false', 'no', 'off')


def cache_dir() -> Path:
    if os.environ.get(CACHE_DIR_ENV):
        base = Path(os.environ[CACHE_DIR_ENV]).expanduser()
    elif os.environ.get('XDG_CACHE_HOME'):
        base = Path(os.environ['XDG_CACHE_HOME']).expanduser() / 'amslam'
    else:
        base = Path.home() / '.cache' / 'amslam'
    return base / SUBDIR


def _files(root: Path) -> Iterator[Path]:
    for folder in (root, root / 'layouts'):
        if folder.is_dir():
            yield from sorted(p for p in folder.iterdir() if p.is_file())


def key(root: Path, code_files: list[Path]) -> str:
    """The entry name of a data directory read by the given code (see the module docstring)."""
    digest = hashlib.sha256(f'format {FORMAT}\nroot {root}\n'.encode())
    for path in _files(root):
        stat = path.stat()
        digest.update(f'{path.relative_to(root)} {stat.st_size} {stat.st_mtime_ns}\n'.encode())
    for path in code_files:
        digest.update(path.name.encode() + b'\n' + path.read_bytes())
    return digest.hexdigest()[:32]


@contextmanager
def _locked(path: Path) -> Iterator[None]:
    with open(path, 'a+b') as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _load(path: Path) -> object | None:
    try:
        with open(path, 'rb') as stream:
            value = pickle.load(stream)
    except FileNotFoundError:
        return None
    except Exception as exc:  # a truncated or foreign file: rebuild it
        LOG.warning('ALFRED store cache %s unreadable (%s): reading the data again', path, exc)
        return None
    os.utime(path)  # least recently used goes first
    return value


def _write(path: Path, value: object) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix='.tmp-', suffix='.pkl')
    try:
        with os.fdopen(fd, 'wb') as stream:
            pickle.dump(value, stream, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _prune(folder: Path, keep: Path) -> None:
    entries = sorted(folder.glob('*.pkl'), key=lambda p: p.stat().st_mtime, reverse=True)
    for old in [p for p in entries if p != keep][MAX_ENTRIES - 1:]:
        old.unlink(missing_ok=True)
        old.with_suffix('.lock').unlink(missing_ok=True)


def cached(root: Path, code_files: list[Path], build: Callable[[], T],
           check: Callable[[object], bool]) -> T:
    """``build()``, or the entry of ``root`` when there is one that passes ``check``."""
    if not enabled():
        return build()
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        entry = folder / f'{key(root, code_files)}.pkl'
        lock = entry.with_suffix('.lock')
        lock.touch()
    except OSError as exc:
        LOG.warning('ALFRED store cache unavailable (%s): reading the data', exc)
        return build()
    with _locked(lock):
        value = _load(entry)
        if value is not None and check(value):
            return value  # type: ignore[return-value]
        built = build()
        try:
            _write(entry, built)
            _prune(folder, entry)
        except (OSError, pickle.PicklingError) as exc:
            LOG.warning('ALFRED store cache not written (%s)', exc)
        return built
