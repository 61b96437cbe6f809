"""results.jsonl: one JSON object per episode, read back safely, resumed, merged.

A line that does not parse (a run cut short while writing it, a hand edit) is never dropped
silently: reading reports it with its line number; ``--resume`` moves it, as it was, to
``results.broken.jsonl`` beside the file before going on (the episode then runs again); merging
refuses to go on and names the file and line.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

RESULTS = 'results.jsonl'
BROKEN = 'results.broken.jsonl'
KEY_FIELDS = ('split', 'index', 'seed')
# What differs between two runs of the same episode without the episode being different.
VOLATILE_FIELDS = ('wall_time_s', 'worker', 'phase_s')

Key = tuple[str, int, int]


class ResultsError(ValueError):
    """A results file that cannot be used as it is (the message says where and why)."""


@dataclass(frozen=True)
class BrokenLine:
    number: int  # 1-based
    text: str
    reason: str


@dataclass
class Results:
    """The rows of a results file, their raw lines, and the lines that did not parse."""

    path: Path
    rows: list[dict[str, Any]] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)
    broken: list[BrokenLine] = field(default_factory=list)

    def describe_broken(self) -> str:
        return '; '.join(f'{self.path}:{b.number}: {b.reason}' for b in self.broken)


def episode_key(row: Mapping[str, Any]) -> Key:
    return str(row['split']), int(row['index']), int(row['seed'])


def _parse(text: str) -> dict[str, Any]:
    row = json.loads(text)
    if not isinstance(row, dict):
        raise ValueError('not a JSON object')
    missing = [k for k in KEY_FIELDS if k not in row]
    if missing:
        raise ValueError(f"no {', '.join(missing)}")
    episode_key(row)
    return row


def read_results(path: Path) -> Results:
    """Every line of ``path`` (an absent file has none); blank lines are skipped."""
    results = Results(path)
    if not path.is_file():
        return results
    for number, text in enumerate(path.read_text(encoding='utf-8').splitlines(), start=1):
        if not text.strip():
            continue
        try:
            row = _parse(text)
        except (ValueError, TypeError) as error:
            results.broken.append(BrokenLine(number, text, str(error)))
            continue
        results.rows.append(row)
        results.lines.append(text)
    return results


def set_aside_broken(results: Results) -> Path | None:
    """Move the broken lines of a results file to ``results.broken.jsonl`` (appended, as they
    were) and rewrite the file with the good lines only, atomically. Returns the broken file,
    None when nothing was broken."""
    if not results.broken:
        return None
    broken_path = results.path.with_name(BROKEN)
    with broken_path.open('a', encoding='utf-8') as stream:
        for line in results.broken:
            stream.write(line.text + '\n')
        stream.flush()
        os.fsync(stream.fileno())
    tmp = results.path.with_name(results.path.name + '.tmp')
    tmp.write_text(''.join(line + '\n' for line in results.lines), encoding='utf-8')
    os.replace(tmp, results.path)
    return broken_path


def append_row(path: Path, row: Mapping[str, Any]) -> None:
    """One episode's line, flushed to disk before returning (a crash loses at most it)."""
    with path.open('a', encoding='utf-8') as stream:
        stream.write(json.dumps(row) + '\n')
        stream.flush()
        os.fsync(stream.fileno())


def check_same_run(rows: Iterable[Mapping[str, Any]], variant: str, subgoals: str,
                   overrides: str = '') -> None:
    """ResultsError when ``rows`` were made by another variant, subgoal source or other
    ``--param`` overrides (``overrides``: as a variant's ``parts['parameters']`` lists them)."""
    for row in rows:
        theirs = (row.get('variant'), _subgoals_of(row))
        if theirs != (variant, subgoals):
            raise ResultsError(
                f'the results already there are of variant {theirs[0]} with subgoals '
                f'{theirs[1]}, not {variant} with {subgoals}: choose another --out')
        given = str(row.get('parts', {}).get('parameters', ''))
        if given != overrides:
            raise ResultsError(
                f"the results already there were run with --param overrides "
                f"{given or '(none)'!r}, not {overrides or '(none)'!r}: choose another --out")


def _subgoals_of(row: Mapping[str, Any]) -> str:
    source = row.get('parameters', {}).get('execution_node', {}).get('subgoal_source')
    return str(source) if source is not None else 'oracle'


def done_indices(rows: Iterable[Mapping[str, Any]], split: str, seed: int) -> set[int]:
    """Task indices of ``split`` and ``seed`` that already have a row."""
    return {i for s, i, e in map(episode_key, rows) if (s, e) == (split, seed)}


def comparable(row: Mapping[str, Any]) -> dict[str, Any]:
    """A row without the fields that differ from run to run of the same episode."""
    return {k: v for k, v in row.items() if k not in VOLATILE_FIELDS}


def merge_results(sources: Sequence[Results]) -> list[dict[str, Any]]:
    """The rows of every source, one per episode, in (split, seed, index) order.

    ResultsError on a broken line anywhere, on rows of different variants, or on one episode
    with two different results (the same result twice, as when a shard was run twice, is kept
    once).
    """
    broken = [s.describe_broken() for s in sources if s.broken]
    if broken:
        raise ResultsError('broken lines, nothing merged: ' + '; '.join(broken)
                           + ' (fix or delete them, or run the shard again with --resume)')
    merged: dict[Key, tuple[dict[str, Any], Path]] = {}
    variants: dict[tuple[Any, str], Path] = {}
    for source in sources:
        for row in source.rows:
            variants.setdefault((row.get('variant'), _subgoals_of(row)), source.path)
            key = episode_key(row)
            if key in merged and comparable(merged[key][0]) != comparable(row):
                raise ResultsError(f'{key[0]}/{key[1]} (seed {key[2]}) has different results '
                                   f'in {merged[key][1]} and {source.path}')
            merged.setdefault(key, (row, source.path))
    if len(variants) > 1:
        found = ', '.join(f'{v} with subgoals {s} ({p})' for (v, s), p in variants.items())
        raise ResultsError(f'the results are of different variants: {found}')
    return [merged[key][0] for key in sorted(merged, key=lambda k: (k[0], k[2], k[1]))]
