"""orchestrate.py merge: the results folders of the shards of one evaluation as one.

    orchestrate.py merge DIR... --out DIR

Reads ``DIR/results.jsonl`` of every folder (a broken line anywhere stops it, naming the file and
line, before anything is written), keeps one row per episode (the same episode with different
results in two folders is an error), and writes ``results.jsonl`` (in task order),
``summary.json`` (the same summary as ``eval``, plus where each part came from and the runs and
node figures of each folder) and the table.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from amslam_bringup.report import build_summary, format_table, write_summary
from amslam_bringup.results import RESULTS, ResultsError, merge_results, read_results
from amslam_bringup.runtime import log


def add_merge_parser(sub: Any) -> None:
    parser = sub.add_parser('merge', help='merge the results folders of shards into one')
    parser.add_argument('dirs', nargs='+', type=Path, metavar='DIR',
                        help='results folders (each with results.jsonl)')
    parser.add_argument('--out', type=Path, required=True, help='the merged results folder')
    parser.set_defaults(handler=run_merge_command)


def _source_summary(folder: Path) -> dict[str, Any]:
    try:
        summary = json.loads((folder / 'summary.json').read_text(encoding='utf-8'))
    except (OSError, json.JSONDecodeError):
        return {}
    return summary if isinstance(summary, dict) else {}


def merge_folders(dirs: list[Path], out: Path) -> dict[str, Any]:
    """Merge ``dirs`` into ``out``; ResultsError (nothing written) when they cannot be."""
    missing = [str(d / RESULTS) for d in dirs if not (d / RESULTS).is_file()]
    if missing:
        raise ResultsError(f"no results file: {', '.join(missing)}")
    target = out / RESULTS
    if target.exists():
        raise ResultsError(f'{target} exists; merge into a new folder')
    rows = merge_results([read_results(d / RESULTS) for d in dirs])
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / (RESULTS + '.tmp')
    tmp.write_text(''.join(json.dumps(row) + '\n' for row in rows), encoding='utf-8')
    tmp.replace(target)
    summary = build_summary(rows)
    sources = {str(d): _source_summary(d) for d in dirs}
    summary['merged_from'] = [str(d) for d in dirs]
    summary['runs'] = [dict(run, folder=name) for name, s in sources.items()
                       for run in s.get('runs', []) if isinstance(run, dict)]
    summary['resources'] = {name: s['resources'] for name, s in sources.items()
                            if 'resources' in s}
    summary['processes_left'] = sorted({p for s in sources.values()
                                        for p in s.get('processes_left', [])})
    write_summary(out, summary)
    return summary


def run_merge_command(args: argparse.Namespace) -> int:
    try:
        summary = merge_folders(args.dirs, args.out)
    except ResultsError as error:
        log(f'error: {error}')
        return 2
    log(f"{summary.get('episodes', 0)} episodes from {len(args.dirs)} folder(s) in {args.out}")
    print(format_table(summary), flush=True)
    return 0
