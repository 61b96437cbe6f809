"""Ranked readings of the target parser: top-k and the ORACLE scene choice (no model needed)."""

from __future__ import annotations

from collections.abc import Sequence

import pytest

from amslam_interaction.parsers.evaluation import ranked_metrics
from amslam_interaction.parsers.inference import TargetCandidate
from amslam_interaction.parsers.labels import TargetExample


def _row(target: str, container: str, plan: str) -> TargetExample:
    return TargetExample('go', 'pick', target, container, 'PickupObject', plan, 0, 0)


class _Ranked:
    """Stands in for a LoadedParser: fixed readings per input text."""

    def __init__(self, readings: list[list[tuple[str, str]]]) -> None:
        self.readings = readings

    def candidates(self, texts: Sequence[str], next_texts: Sequence[str]
                   ) -> list[tuple[TargetCandidate, ...]]:
        assert len(texts) == len(next_texts) == len(self.readings)
        return [tuple(TargetCandidate(t, c, 0.5 ** k) for k, (t, c) in enumerate(r))
                for r in self.readings]


def test_top_k_and_the_oracle_scene_choice() -> None:
    rows = [_row('Bowl', 'TVStand', 'living'), _row('Knife', 'CounterTop', 'kitchen'),
            _row('Fridge', 'None', 'kitchen'), _row('Pen', 'Desk', 'bedroom')]
    readings = [
        [('Bowl', 'Dresser'), ('Bowl', 'Shelf'), ('Bowl', 'TVStand')],  # 3rd; scene has TVStand
        [('ButterKnife', 'CounterTop'), ('Knife', 'CounterTop')],       # 2nd; scene has both
        [('Fridge', 'None')],                                           # 1st
        [('Pen', 'Dresser'), ('Pencil', 'Desk'), ('Pen', 'Shelf'), ('Pen', 'Box'),
         ('Pen', 'Desk')],                                              # 5th; nothing in scene
    ]
    scenes = {'living': frozenset({'Bowl', 'TVStand'}),
              'kitchen': frozenset({'Knife', 'ButterKnife', 'CounterTop', 'Fridge'}),
              'bedroom': frozenset()}
    got = ranked_metrics(_Ranked(readings), rows, lambda r: scenes[r.trajectory])
    assert got['target_and_container_top3_accuracy'] == pytest.approx(3 / 4)
    assert got['target_and_container_top5_accuracy'] == pytest.approx(1.0)
    # living: the TVStand reading is the only one in the scene; kitchen: the ButterKnife one
    # comes first and is in the scene too (wrong); bedroom: nothing present, so the first (wrong)
    assert got['oracle_scene_target_and_container_accuracy'] == pytest.approx(2 / 4)
    assert got['oracle_scene_note'].startswith('ORACLE')
    assert 'oracle_scene_target_and_container_accuracy' not in ranked_metrics(
        _Ranked(readings), rows)
