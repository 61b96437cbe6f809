"""Build the compact ALFRED data directory from an original ALFRED download.

    python -m amslam_sim.alfred.convert --alfred-root ~/alfred/data --out ~/amslam_data/alfred

Input (ALFRED's release layout): ``<root>/json_2.1.0/<split>/<task folder>/<trial>/traj_data.json``
and the floor-plan files ``gen/layouts/FloorPlanN-{layout.npy,objects.json,openable.json}``
(searched in ``<root>/gen/layouts``, ``<root>/layouts`` and ``<root>/../gen/layouts``).

Output (what :mod:`amslam_sim.alfred.data` reads):

- ``<split>.jsonl.gz``: one trajectory per line, in the order of the sorted folder paths: the
  original ``traj_data.json`` without its ``images`` list, every low-level action's
  ``api_action`` trimmed to ``action``, ``objectId`` and ``receptacleObjectId`` (what replaying
  needs), plus ``source_path`` (``<split>/<task folder>/<trial>``);
- ``layouts/``: the layout files of the floor plans those trajectories use;
- ``constants.json``: copied from ``--constants`` or ``<root>/constants.json``, else the literal
  tables of ALFRED's ``gen/constants.py``;
- ``splits.json``: copied from ``--splits``, else the held-out floor plans of the default data
  directory (or the project's four: FloorPlan7, 201, 309, 408).

Splits ``--splits-to-convert`` (default: every folder under json_2.1.0 except ALFRED's
withheld evaluation splits valid_unseen, tests_seen and tests_unseen). The output directory
then serves ``alfred_<split>`` for each of them (``train`` also gives ``alfred_dev_unseen``).
"""

from __future__ import annotations

import argparse
import ast
import gzip
import json
import shutil
import sys
from pathlib import Path
from typing import Any

from amslam_common.progress import NullStream, Progress
from amslam_sim.alfred import data as alfred_data

API_KEYS = ('action', 'objectId', 'receptacleObjectId')
LAYOUT_SUFFIXES = ('-layout.npy', '-objects.json', '-openable.json')
DEFAULT_HELD_OUT = ('FloorPlan7', 'FloorPlan201', 'FloorPlan309', 'FloorPlan408')
# ALFRED's evaluation splits: the project never uses them, so they are converted only when named.
WITHHELD = ('valid_unseen', 'tests_seen', 'tests_unseen')
CONSTANT_NAMES = (
    'AGENT_STEP_SIZE', 'CAMERA_HEIGHT_OFFSET', 'GOALS', 'MAX_NUM_OF_OBJ_INSTANCES',
    'MOVABLE_RECEPTACLES', 'NON_RECEPTACLES', 'OBJECTS', 'OBJECTS_PLURAL', 'OBJECTS_SINGULAR',
    'OPENABLE_CLASS_LIST', 'RECEPTACLES', 'VAL_ACTION_OBJECTS', 'VAL_RECEPTACLE_OBJECTS',
    'VISIBILITY_DISTANCE', 'SCREEN_WIDTH', 'SCREEN_HEIGHT',
)


class ConvertError(RuntimeError):
    """The input is not an ALFRED download (with the reason)."""


def compact(traj: dict[str, Any], source_path: str) -> dict[str, Any]:
    """One trajectory in the compact format."""
    out = {k: v for k, v in traj.items() if k != 'images'}
    plan = dict(out.get('plan', {}))
    lows = []
    for low in plan.get('low_actions', []):
        low = dict(low)
        api = low.get('api_action', {})
        low['api_action'] = {k: api[k] for k in API_KEYS if k in api}
        lows.append(low)
    plan['low_actions'] = lows
    out['plan'] = plan
    out['source_path'] = source_path
    return out


def find_layouts(root: Path) -> Path:
    for candidate in (root / 'gen' / 'layouts', root / 'layouts', root.parent / 'gen' / 'layouts'):
        if candidate.is_dir():
            return candidate
    raise ConvertError(f'no gen/layouts folder under {root} (FloorPlanN-layout.npy, '
                       '-objects.json, -openable.json)')


def _sets_to_lists(value: Any) -> Any:
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    if isinstance(value, dict):
        return {k: _sets_to_lists(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_sets_to_lists(v) for v in value]
    return value


def constants_from_python(path: Path) -> dict[str, Any]:
    """The literal tables of ALFRED's ``gen/constants.py`` (assignments whose value is a literal;
    sets become sorted lists)."""
    tree = ast.parse(path.read_text())
    out: dict[str, Any] = {}
    for node in tree.body:
        if not isinstance(node, ast.Assign) or len(node.targets) != 1:
            continue
        target = node.targets[0]
        if isinstance(target, ast.Name) and target.id in CONSTANT_NAMES:
            try:
                out[target.id] = _sets_to_lists(ast.literal_eval(node.value))
            except ValueError:
                continue
    if 'OBJECTS' not in out or 'VAL_RECEPTACLE_OBJECTS' not in out:
        raise ConvertError(f'{path} does not define OBJECTS and VAL_RECEPTACLE_OBJECTS as '
                           'literals')
    return out


def _write_constants(root: Path, out: Path, constants: Path | None) -> None:
    target = out / 'constants.json'
    for candidate in (constants, root / 'constants.json'):
        if candidate is not None and candidate.is_file():
            shutil.copyfile(candidate, target)
            return
    for py in (root / 'gen' / 'constants.py', root.parent / 'gen' / 'constants.py'):
        if py.is_file():
            target.write_text(json.dumps(constants_from_python(py), indent=1))
            return
    raise ConvertError(f'no constants: pass --constants FILE (a constants.json) or run on a '
                       f'checkout with gen/constants.py (searched under {root})')


def _write_splits(out: Path, splits: Path | None) -> None:
    target = out / 'splits.json'
    if splits is not None:
        shutil.copyfile(splits, target)
        return
    try:
        held = sorted(alfred_data.held_out_floor_plans())
    except (alfred_data.AlfredDataError, OSError, KeyError):
        held = list(DEFAULT_HELD_OUT)
    target.write_text(json.dumps({
        'about': 'Train floor plans held out of every training set: the unseen-scene '
                 'development split alfred_dev_unseen.',
        'dev_unseen_floor_plans': held}, indent=1))


def convert(root: Path, out: Path, splits_to_convert: list[str] | None = None,
            constants: Path | None = None, splits: Path | None = None,
            quiet: bool = False) -> dict[str, int]:
    """Convert; returns the number of trajectories written per split."""
    json_root = root / 'json_2.1.0'
    if not json_root.is_dir():
        raise ConvertError(f'{root} has no json_2.1.0 folder (expected json_2.1.0/<split>/'
                           '<task>/<trial>/traj_data.json)')
    layouts = find_layouts(root)
    names = splits_to_convert or sorted(p.name for p in json_root.iterdir()
                                        if p.is_dir() and p.name not in WITHHELD)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'layouts').mkdir(exist_ok=True)
    counts: dict[str, int] = {}
    floor_plans: set[str] = set()
    for split in names:
        files = sorted((json_root / split).glob('*/*/traj_data.json'))
        if not files:
            raise ConvertError(f'no trajectories in {json_root / split}')
        bar = Progress(len(files), f'convert {split}', stream=NullStream() if quiet else None)
        with gzip.open(out / f'{split}.jsonl.gz', 'wt', encoding='utf-8') as stream:
            for path in files:
                traj = json.loads(path.read_text())
                rel = path.parent.relative_to(json_root).as_posix()
                line = compact(traj, rel)
                floor_plans.add(line['scene']['floor_plan'])
                stream.write(json.dumps(line, separators=(',', ':')) + '\n')
                bar.update(1)
        bar.close()
        counts[split] = len(files)
    for fp in sorted(floor_plans):
        for suffix in LAYOUT_SUFFIXES:
            src = layouts / f'{fp}{suffix}'
            if not src.is_file():
                raise ConvertError(f'missing {src}')
            shutil.copyfile(src, out / 'layouts' / src.name)
    _write_constants(root, out, constants)
    _write_splits(out, splits)
    return counts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--alfred-root', required=True, type=Path,
                        help='folder holding json_2.1.0/ (and gen/layouts/)')
    parser.add_argument('--out', required=True, type=Path, help='compact data directory')
    parser.add_argument('--splits-to-convert', nargs='*', default=None,
                        help='splits under json_2.1.0 (default: all but the withheld ones)')
    parser.add_argument('--constants', type=Path, default=None, help='a constants.json to copy')
    parser.add_argument('--splits', type=Path, default=None, help='a splits.json to copy')
    args = parser.parse_args(argv)
    try:
        counts = convert(args.alfred_root, args.out, args.splits_to_convert, args.constants,
                         args.splits)
    except ConvertError as error:
        print(f'alfred_convert: {error}', file=sys.stderr)
        return 2
    print(json.dumps({'out': str(args.out), 'trajectories': counts}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
