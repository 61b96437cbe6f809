"""The converter, on a tiny synthetic ALFRED download made from three real trajectories."""

from __future__ import annotations

import gzip
import json
import shutil
from pathlib import Path

import pytest

from amslam_sim.alfred import data as alfred_data

pytestmark = [
    pytest.mark.data,
    pytest.mark.skipif(not alfred_data.has_data(),
                       reason='no ALFRED data directory (set AMSLAM_ALFRED_DATA)'),
]


def _original(traj: dict) -> dict:
    """What traj_data.json looks like in ALFRED's release: images, full api_action entries."""
    out = {k: v for k, v in traj.items() if k != 'source_path'}
    out['images'] = [{'high_idx': 0, 'image_name': f'{k:09d}.png', 'low_idx': k}
                     for k in range(3)]
    plan = dict(out['plan'])
    plan['low_actions'] = [
        {**low, 'api_action': {**low['api_action'], 'forceAction': True, 'moveMagnitude': 0.0}}
        for low in plan['low_actions']]
    out['plan'] = plan
    return out


def _python_constants(constants: dict) -> str:
    """A gen/constants.py with literal tables (VAL_RECEPTACLE_OBJECTS with sets, as ALFRED's)."""
    import ast

    recep = constants['VAL_RECEPTACLE_OBJECTS']
    recep = ast.literal_eval(recep) if isinstance(recep, str) else recep
    lines = ['import os', 'ALFRED_ROOT = os.environ.get("ALFRED_ROOT", ".")']
    for name in ('OBJECTS', 'OPENABLE_CLASS_LIST', 'MOVABLE_RECEPTACLES', 'RECEPTACLES',
                 'VAL_ACTION_OBJECTS', 'VISIBILITY_DISTANCE'):
        lines.append(f'{name} = {constants[name]!r}')
    sets = ', '.join(f'{k!r}: {set(v)!r}' for k, v in recep.items())
    lines.append(f'VAL_RECEPTACLE_OBJECTS = {{{sets}}}')
    lines.append('SCENE_TYPE = {k: v for k, v in []}')  # not a literal: skipped
    return '\n'.join(lines) + '\n'


@pytest.fixture()
def download(tmp_path: Path) -> tuple[Path, list[dict]]:
    src = alfred_data.data_dir()
    seen = list(alfred_data.load_split('alfred_valid_seen'))
    picked = [seen[0], seen[1], next(t for t in seen if t['task_type'] != seen[0]['task_type'])]
    root = tmp_path / 'alfred'
    for t in picked:
        folder = root / 'json_2.1.0' / t['source_path']
        folder.mkdir(parents=True)
        (folder / 'traj_data.json').write_text(json.dumps(_original(t)))
    layouts = root / 'gen' / 'layouts'
    layouts.mkdir(parents=True)
    for f in (src / 'layouts').glob('*'):
        if f.name.split('-')[0] in {t['scene']['floor_plan'] for t in picked}:
            shutil.copyfile(f, layouts / f.name)
    constants = json.loads((src / 'constants.json').read_text())
    (root / 'gen' / 'constants.py').write_text(_python_constants(constants))
    return root, picked


def test_convert_builds_the_compact_format(download, tmp_path):
    from amslam_sim.alfred.convert import convert
    from amslam_sim.alfred.replica import AlfredReplicaProvider
    from amslam_sim.alfred.rules import tables

    root, picked = download
    out = tmp_path / 'compact'
    assert convert(root, out, quiet=True) == {'valid_seen': 3}
    with gzip.open(out / 'valid_seen.jsonl.gz', 'rt') as stream:
        lines = [json.loads(line) for line in stream]
    want = sorted(picked, key=lambda t: t['source_path'])
    assert lines == want  # images dropped, api_action trimmed, source_path added, order sorted
    fps = {t['scene']['floor_plan'] for t in picked}
    assert {p.name.split('-')[0] for p in (out / 'layouts').iterdir()} == fps
    t = tables(str(out))
    assert t.accepts_type('CoffeeMachine', 'Mug') and 'Fridge' in t.openable
    assert json.loads((out / 'splits.json').read_text())['dev_unseen_floor_plans']
    provider = AlfredReplicaProvider(str(out))
    assert provider.splits() == ['alfred_valid_seen']
    spec = provider.episode('alfred_valid_seen', 0)
    assert spec.task.task_id.startswith(want[0]['task_id'])


def test_convert_cli_and_its_errors(download, tmp_path, capsys):
    from amslam_sim.alfred.convert import main

    root, _ = download
    assert main(['--alfred-root', str(tmp_path / 'missing'), '--out', str(tmp_path / 'x')]) == 2
    assert 'json_2.1.0' in capsys.readouterr().err
    constants = alfred_data.data_dir() / 'constants.json'
    out = tmp_path / 'cli'
    assert main(['--alfred-root', str(root), '--out', str(out), '--constants',
                 str(constants)]) == 0
    assert json.loads(capsys.readouterr().out)['trajectories'] == {'valid_seen': 3}
    assert (out / 'constants.json').read_bytes() == constants.read_bytes()
