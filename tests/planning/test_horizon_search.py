"""Horizon search on arrival, backtracking order, random-horizon variant."""

import numpy as np
import pytest

from amslam_mapping.observations import Detection
from amslam_planning.horizon_search import (
    ALL_HORIZONS,
    HorizonSearch,
    backtrack_horizons,
    horizon_actions,
    mask_score,
    random_horizon,
    sweep_actions,
    sweep_order,
)


def det(t, area, conf=0.9):
    m = np.zeros((30, 30), dtype=bool)
    m.flat[:area] = True
    return Detection(t, m, conf)


def run(search, scene):
    """Drive a search: scene(h) -> detections; returns the executed actions."""
    actions = []
    search.observe(scene(search.horizon))
    h = search.horizon
    while (a := search.next_action()) is not None:
        actions.append(a)
        h += 15 if a == 'LookDown' else -15
        assert -30 <= h <= 60
        assert h == search.horizon
        search.observe(scene(h))
    return actions, h


def test_horizon_actions():
    assert horizon_actions(30, 60) == ['LookDown', 'LookDown']
    assert horizon_actions(30, -15) == ['LookUp'] * 3
    assert horizon_actions(0, 0) == []
    with pytest.raises(ValueError):
        horizon_actions(30, 75)
    with pytest.raises(ValueError):
        horizon_actions(20, 30)


def test_sweep_visits_all_six_from_the_nearer_end():
    assert sweep_order(30) == [60, 45, 30, 15, 0, -15]
    assert sweep_order(0) == [-15, 0, 15, 30, 45, 60]
    steps = sweep_actions(30)
    flat = [a for acts, _ in steps for a in acts]
    assert flat == ['LookDown'] * 2 + ['LookUp'] * 5
    assert [h for _, h in steps] == [60, 45, 30, 15, 0, -15]


def test_mask_score_uses_confidence_above_08_and_target_type():
    dets = [det('Apple', 50, 0.9), det('Apple', 400, 0.8), det('Mug', 900, 1.0),
            det('Apple', 70, 0.81)]
    assert mask_score(dets, 'Apple') == 70
    assert mask_score(dets, 'Tomato') == 0
    assert mask_score([det('SinkBasin', 30)], 'Sink') == 30


def test_search_picks_largest_mask_and_goes_there():
    areas = {60: 0, 45: 100, 30: 300, 15: 250, 0: 0, -15: 0}

    def scene(h):
        return [det('Apple', areas.get(h, 0)), det('Apple', 999, 0.5),  # low confidence
                det('Bread', 2000)] if areas.get(h, 0) else [det('Bread', 2000)]

    s = HorizonSearch('Apple', start_horizon=30)
    actions, final = run(s, scene)
    assert s.best_horizon == 30 and final == 30 and s.done
    assert actions == ['LookDown'] * 2 + ['LookUp'] * 5 + ['LookDown'] * 3
    assert s.scores['Apple'] == areas
    assert s.backtrack_order() == [30, 45, 15]


def test_fallback_types_and_default():
    s = HorizonSearch('Apple', 30, fallback_types=('Fridge',))
    _, final = run(s, lambda h: [det('Fridge', 200 if h == 45 else 20)])
    assert (s.best_horizon, s.scored_type, final) == (45, 'Fridge', 45)
    s = HorizonSearch('Apple', 0, fallback_types=('Fridge',))
    actions, final = run(s, lambda h: [])
    assert s.best_horizon == 30 and s.scored_type is None and final == 30
    assert actions[:1] == ['LookUp']  # from 0 the sweep starts at -15


def test_ties_prefer_paper_order_and_start_outside_set():
    s = HorizonSearch('Apple', -30)
    _, final = run(s, lambda h: [det('Apple', 10)] if h in (15, 0) else [])
    assert final == 15  # equal areas at 15 and 0: 15 comes first in {60, ..., -15}
    assert -30 not in s.scores['Apple']


def test_backtracking_order_clipped():
    assert backtrack_horizons(30) == [30, 45, 15]
    assert backtrack_horizons(60) == [60, 45]
    assert backtrack_horizons(-15) == [-15, 0, -30]
    assert backtrack_horizons(-30) == [-30, -15]
    s = HorizonSearch('Apple', 30)
    s.horizon = 45
    assert s.actions_to(15) == ['LookUp', 'LookUp'] and s.horizon == 15


def test_random_horizon_seeded_and_uniform():
    a = [random_horizon(np.random.default_rng(5)) for _ in range(3)]
    assert len(set(a)) == 1  # same seed, same draw
    rng = np.random.default_rng(0)
    draws = [random_horizon(rng) for _ in range(7000)]
    counts = {h: draws.count(h) for h in ALL_HORIZONS}
    assert set(counts) == set(draws) == set(ALL_HORIZONS)
    assert all(850 < c < 1150 for c in counts.values())
