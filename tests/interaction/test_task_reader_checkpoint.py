"""The shipped task reader: its files and sidecar, and the readings it recorded for its fixed
sample of tasks (held-out train floor plans), reproduced (no ALFRED data needed)."""

from __future__ import annotations

import pytest

from amslam_interaction.task_reader import checkpoint
from amslam_interaction.task_reader.checkpoint import load_task_reader, parser_hashes, read_sidecar

MAX_BYTES = 20 * 1024 * 1024


@pytest.fixture(scope='module')
def sidecar() -> dict:
    return read_sidecar()


def test_files_and_sidecar(sidecar) -> None:
    weights = checkpoint.DEFAULT_DIR / f'{checkpoint.NAME}.pt'
    side = checkpoint.DEFAULT_DIR / f'{checkpoint.NAME}.json'
    assert weights.stat().st_size + side.stat().st_size <= MAX_BYTES
    assert sidecar['command'].startswith('python -m amslam_interaction.task_reader train')
    assert sidecar['seed'] == 0 and sidecar['total_seconds'] > 0
    assert sidecar['goal_model_training']['train_seconds'] > 0
    data = sidecar['data']
    assert data['train_split'] == 'alfred_train' and len(data['tune_floor_plans']) == 11
    assert 'alfred_dev_unseen' in data['never_read']
    tune = sidecar['metrics']['tune']
    assert tune['tasks'] > 1000 and 0 < tune['task_reader']['task_accuracy'] <= 1
    assert len(sidecar['templates']['bank']) > 50


@pytest.mark.slow
def test_fixed_sample_is_reproduced(sidecar) -> None:
    if parser_hashes() != sidecar['parsers']['sha256']:
        pytest.fail('the shipped parsers are not the ones this task reader was tuned with: '
                    'retrain it (python -m amslam_interaction.task_reader train)')
    sample = sidecar['fixed_sample']
    reader = load_task_reader()
    readings = reader.read_batch([(t['goal'], t['instructions']) for t in sample['tasks']])
    right = 0
    for task, reading in zip(sample['tasks'], readings, strict=True):
        types = [s.type for s in reading.subgoals]
        pairs = [[i, t, c] for i, (t, c) in sorted(reading.label_pairs.items())]
        assert (types, pairs) == (task['read_types'], task['read_pairs']), task['task_id']
        right += types == task['types'] and pairs == task['pairs']
    assert right / len(readings) == pytest.approx(sample['task_accuracy'], abs=1e-4)
    assert sample['n'] >= 30
    # the reader is right at least as often as the per-instruction parsers on the sample
    assert sample['task_accuracy'] >= sample['parsers_task_accuracy']


def test_reading_is_consistent_and_named_for_execution() -> None:
    reader = load_task_reader()
    r = reader.read('Put a heated slice of apple in the fridge.', [
        'Go to the counter.', 'Pick up the knife.', 'Go to the apple on the table.',
        'Slice the apple.', 'Go to the counter.', 'Put the knife down.', 'Go back to the table.',
        'Pick up a slice of apple.', 'Go to the microwave.', 'Heat the apple slice.',
        'Go to the fridge.', 'Put the apple slice in the fridge.'])
    kinds = [s.type for s in r.subgoals]
    assert kinds.count('GotoLocation') == 6 and 'SliceObject' in kinds and 'HeatObject' in kinds
    assert r.task_type == 'pick_heat_then_place_in_recep'
    pick_slice = r.subgoals[7]
    assert pick_slice.type == 'PickupObject' and pick_slice.target == 'AppleSliced'
    assert r.subgoals[6].target == 'AppleSliced'  # the navigation names what it goes to
    assert r.label_pairs[6][0] == 'Apple'  # the parsers' labels name a slice by its object
    assert r.subgoals[2].container == r.subgoals[6].container  # back where it was cut
    assert r.subgoals[8].target == 'Microwave' and r.subgoals[9].receptacle == 'Microwave'
    assert r.subgoals[11].receptacle == r.subgoals[10].target == 'Fridge'
    assert r.subgoals[1].target in ('Knife', 'ButterKnife')


def test_bad_input_is_refused() -> None:
    reader = load_task_reader()
    for goal, steps in (('', ['Go to the fridge.']), ('Cool an apple.', []),
                        ('Cool an apple.', ['...'])):
        with pytest.raises(ValueError):
            reader.read(goal, steps)
