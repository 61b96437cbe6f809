"""The colour-only baseline: the lookup table, the IoU, and fit / eval on a tiny ALFRED sample."""

from __future__ import annotations

import json
from collections.abc import Callable

import numpy as np
import pytest

from amslam_sim.tools import colour_baseline as baseline
from amslam_sim.tools.colour_table import UNSEEN, ColourCounts, Confusion, classify, colour_bins
from tests.support.alfred import NEEDS_ALFRED


def test_bins_quantise_to_32_levels_per_channel() -> None:
    rgb = np.array([[[0, 0, 0], [7, 7, 7], [8, 0, 0], [255, 255, 255]]], dtype=np.uint8)
    assert colour_bins(rgb).tolist() == [[0, 0, 32 * 32, 32 ** 3 - 1]]


def test_table_takes_the_most_frequent_type_of_each_colour() -> None:
    counts = ColourCounts(n_types=3, batch_pixels=5)
    red, blue = (250, 0, 0), (0, 0, 250)
    counts.add(np.array([[red, red, blue]], dtype=np.uint8), np.array([[1, 1, 2]]))
    counts.add(np.array([[red, blue, blue]], dtype=np.uint8), np.array([[2, 2, 0]]))
    table = counts.table()
    frame = np.array([[red, blue, (0, 250, 0)]], dtype=np.uint8)
    assert classify(table, frame).tolist() == [[1, 2, UNSEEN]]


def test_iou_counts_unseen_colours_as_misses() -> None:
    conf = Confusion(n_types=3)
    conf.add(np.array([[0, 0, 1, 1]]), np.array([[0, UNSEEN, 1, 0]]))
    iou = conf.iou()
    assert iou == {0: pytest.approx(1 / 3), 1: pytest.approx(1 / 2)}
    assert conf.pixel_accuracy() == pytest.approx(0.5)


TINY = baseline.Sampling(trajectories=2, every=4, size=48)


def needs_alfred(test: Callable[..., None]) -> Callable[..., None]:
    for mark in NEEDS_ALFRED:
        test = mark(test)
    return test


@needs_alfred
@pytest.mark.parametrize('appearance', ['flat', 'varied'])
def test_fit_and_eval_on_a_tiny_sample(appearance: str) -> None:
    table, facts = baseline.fit(appearance, TINY, progress=False)
    assert facts['frames'] > 4 and facts['bins_seen'] > 10 and table.shape == (32 ** 3,)
    out = baseline.evaluate(table, appearance, TINY, progress=False)
    assert out['split'] == 'alfred_dev_unseen' and out['frames'] > 4
    assert 0.0 <= out['mean_iou'] <= 1.0 and out['types'] == len(out['per_type'])
    if appearance == 'flat':
        assert out['per_type']['Floor'] > 0.95        # a flat colour per type: the table knows it
    else:
        assert out['mean_iou'] < 0.35


@needs_alfred
def test_cli_fit_then_eval_writes_and_reads_the_table(tmp_path, capsys) -> None:
    path = tmp_path / 'flat.npz'
    common = ['--trajectories', '1', '--every', '6', '--size', '32', '--quiet']
    assert baseline.main(['fit', '--appearance', 'flat', '--table', str(path), *common]) == 0
    fitted = json.loads(capsys.readouterr().out)
    assert fitted['table'] == str(path) and path.exists()
    assert baseline.main(['eval', '--appearance', 'flat', '--table', str(path), *common]) == 0
    assert 'mean_iou' in json.loads(capsys.readouterr().out)
