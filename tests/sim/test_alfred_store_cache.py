"""The ALFRED store's disk cache: reused, keyed by the data and the code, robust, bounded, off."""

from __future__ import annotations

import gzip
import json
import os
from pathlib import Path

import pytest

from amslam_sim.alfred import store_cache
from amslam_sim.alfred.store import AlfredStore
from tests.support.alfred import NEEDS_ALFRED, mini_data_dir

pytestmark = NEEDS_ALFRED


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / 'cache'
    monkeypatch.setenv(store_cache.CACHE_DIR_ENV, str(folder))
    monkeypatch.delenv(store_cache.ENABLE_ENV, raising=False)
    return folder / store_cache.SUBDIR


@pytest.fixture
def reads(monkeypatch: pytest.MonkeyPatch) -> list[Path]:
    """Every real read of a data directory, in order."""
    seen: list[Path] = []
    original = AlfredStore.read.__func__  # type: ignore[attr-defined]

    def counting(cls: type[AlfredStore], root: Path) -> AlfredStore:
        seen.append(root)
        return original(cls, root)

    monkeypatch.setattr(AlfredStore, 'read', classmethod(counting))
    return seen


def _same(a: AlfredStore, b: AlfredStore) -> None:
    assert a.split_names() == b.split_names()
    assert a.refs('alfred_mini') == b.refs('alfred_mini')
    assert [a.trajectory(r) for r in a.refs('alfred_mini')] == \
        [b.trajectory(r) for r in b.refs('alfred_mini')]
    assert a.floor_plans() == b.floor_plans()
    assert all(a.evidence(fp) == b.evidence(fp) for fp in a.floor_plans())


def test_the_second_load_comes_from_the_cache_and_equals_a_read(tmp_path, cache, reads):
    root, _ = mini_data_dir(tmp_path / 'data')
    first = AlfredStore.load(root)
    second = AlfredStore.load(root)
    assert reads == [root]
    assert len(list(cache.glob('*.pkl'))) == 1
    _same(second, first)
    _same(second, AlfredStore.read(root))


def test_changed_data_is_a_new_entry_never_the_stale_store(tmp_path, cache, reads):
    root, trajs = mini_data_dir(tmp_path / 'data', n=2)
    assert len(AlfredStore.load(root).refs('alfred_mini')) == 2
    with gzip.open(root / 'mini.jsonl.gz', 'wt') as out:
        out.write(json.dumps(trajs[0]) + '\n')
    assert len(AlfredStore.load(root).refs('alfred_mini')) == 1
    assert len(reads) == 2


def test_changed_code_is_a_new_key(tmp_path):
    root, _ = mini_data_dir(tmp_path / 'data')
    code = tmp_path / 'code.py'
    code.write_text('A = 1\n')
    before = store_cache.key(root, [code])
    assert store_cache.key(root, [code]) == before
    code.write_text('A = 2\n')
    assert store_cache.key(root, [code]) != before


def test_an_unreadable_entry_is_rebuilt(tmp_path, cache, reads):
    root, _ = mini_data_dir(tmp_path / 'data')
    AlfredStore.load(root)
    (entry,) = cache.glob('*.pkl')
    entry.write_bytes(b'not a pickle')
    store = AlfredStore.load(root)
    assert len(reads) == 2 and len(store.refs('alfred_mini')) == 2
    assert AlfredStore.load(root).refs('alfred_mini') == store.refs('alfred_mini')
    assert len(reads) == 2  # the rebuilt entry is good again


def test_an_unwritable_cache_only_costs_the_time(tmp_path, monkeypatch, reads):
    blocker = tmp_path / 'file'
    blocker.write_text('a file where the cache folder would go')
    monkeypatch.setenv(store_cache.CACHE_DIR_ENV, str(blocker))
    root, _ = mini_data_dir(tmp_path / 'data')
    assert len(AlfredStore.load(root).refs('alfred_mini')) == 2
    assert len(AlfredStore.load(root).refs('alfred_mini')) == 2
    assert len(reads) == 2


def test_switched_off_it_reads_every_time(tmp_path, cache, reads, monkeypatch):
    monkeypatch.setenv(store_cache.ENABLE_ENV, '0')
    root, _ = mini_data_dir(tmp_path / 'data')
    AlfredStore.load(root)
    AlfredStore.load(root)
    assert len(reads) == 2 and not cache.exists()


def test_old_entries_are_pruned(tmp_path, cache, monkeypatch):
    cache.mkdir(parents=True)
    for i in range(store_cache.MAX_ENTRIES + 3):
        old = cache / f'old{i}.pkl'
        old.write_bytes(b'x')
        os.utime(old, (1000 + i, 1000 + i))
    root, _ = mini_data_dir(tmp_path / 'data')
    AlfredStore.load(root)
    left = sorted(p.name for p in cache.glob('*.pkl'))
    assert len(left) == store_cache.MAX_ENTRIES
    newest_old = f'old{store_cache.MAX_ENTRIES + 2}.pkl'
    assert newest_old in left and 'old0.pkl' not in left
