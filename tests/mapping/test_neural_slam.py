"""Semantic map accumulation, navigable post-processing on hand-made grids, best cell."""

import numpy as np
import pytest

from amslam_common.vocabulary import LARGE_TYPES, NAVIGABLE_CHANNEL, map_channel
from amslam_mapping.errors import NotObservedError, UnknownClassError
from amslam_mapping.neural_slam import SemanticMap, postprocess_navigable


def grid_from(text):
    """Hand-made confidence grid: '#' = 1.0, '.' = 0, digits d = d / 10, 'h' = 0.96, 's' = 0.95."""
    values = {'#': 1.0, '.': 0.0, 'h': 0.96, 's': 0.95}
    rows = [r.strip() for r in text.strip().splitlines()]
    return np.array([[values[ch] if ch in values else int(ch) / 10 for ch in r] for r in rows])


def as_text(nav):
    return '\n'.join(''.join('#' if v else '.' for v in row) for row in nav)


def test_block_keeps_edges_drops_corners():
    conf = np.ones((4, 5))
    assert as_text(postprocess_navigable(conf)) == '\n'.join([
        '.###.',
        '#####',
        '#####',
        '.###.',
    ])


def test_corridor_and_isolated_cells_removed():
    conf = grid_from('''
        .......
        .#####.
        .......
        ...#...
        .......
    ''')
    # A 1-wide corridor has at most 2 navigable neighbours per cell.
    assert not postprocess_navigable(conf).any()


def test_thresholds_are_strict():
    # Centre confidence 0.95 fails A (> 0.95 needed); 0.96 passes.
    for centre, expect in (('s', False), ('h', True)):
        conf = grid_from(f'''
            .#.
            #{centre}#
            .#.
        ''')
        assert postprocess_navigable(conf)[1, 1] == expect
    # Neighbour confidence exactly 0.5 does not count; 0.6 does.
    for nb, expect in (('5', False), ('6', True)):
        conf = grid_from(f'''
            .#.
            #h{nb}
            ...
        ''')
        assert postprocess_navigable(conf)[1, 1] == expect


def test_low_confidence_neighbours_support_a_strict_centre():
    conf = grid_from('''
        .6.
        6#6
        ...
    ''')
    nav = postprocess_navigable(conf)
    assert nav[1, 1]
    assert nav.sum() == 1  # the 0.6 cells fail A


def test_update_is_max_pooling_and_navigable_uses_postprocessing():
    m = SemanticMap()
    a = np.zeros((21, 10, 7), dtype=np.float32)
    b = np.zeros((21, 10, 7), dtype=np.float32)
    a[NAVIGABLE_CHANNEL] = 0.6
    b[NAVIGABLE_CHANNEL, 5:] = 1.0
    fridge = map_channel('Fridge')
    a[fridge, 0, 3] = 0.7
    b[fridge, 0, 3] = 0.4
    m.update((18, 18, 0), a)
    m.update((18, 18, 0), b)
    conf = m.confidences
    assert conf[fridge, 9, 18] == pytest.approx(0.7)  # 9 ahead of (18, 18) facing up
    assert conf[NAVIGABLE_CHANNEL, 10, 18] == pytest.approx(0.6)
    assert conf[NAVIGABLE_CHANNEL, 8, 18] == 0.0  # beyond the patch
    assert conf[NAVIGABLE_CHANNEL, 14, 18] == pytest.approx(1.0)
    nav = m.navigable()
    # Rows 14..18 (patch rows 5..9) have conf 1; cells there need >= 3 neighbours > 0.5.
    assert nav[14:19, 16:21].all()
    assert not nav[13, 18]  # conf 0.6 fails A
    assert nav[14, 15] and nav[14, 21]  # side cells: 3 neighbours (0.6, 1, 1) > 0.5
    assert not nav[18, 15]  # corner of the patch: only 2


def test_patch_validation():
    m = SemanticMap()
    with pytest.raises(ValueError):
        m.update((18, 18, 0), np.zeros((21, 7, 10)))
    with pytest.raises(ValueError):
        m.update((18, 18, 0), np.full((21, 10, 7), 1.5))


def test_best_cell_ties_go_to_nearest_and_errors():
    m = SemanticMap()
    patch = np.zeros((21, 10, 7), dtype=np.float32)
    c = map_channel('CounterTop')
    patch[c, 0, :] = 1.0  # a counter across the row 9 ahead: (9, 15..21)
    patch[c, 2, 0] = 0.9
    m.update((18, 18, 0), patch)
    assert m.best_cell('CounterTop') == (9, 15)  # row-major first
    assert m.best_cell('CounterTop', near=(12, 30)) == (9, 21)
    with pytest.raises(NotObservedError, match='Fridge'):
        m.best_cell('Fridge')
    with pytest.raises(UnknownClassError):
        m.best_cell('Apple')
    with pytest.raises(UnknownClassError):
        m.channel('NotAThing')
    assert m.channel_index('SinkBasin') == LARGE_TYPES.index('Sink')


def test_confidences_read_only():
    m = SemanticMap()
    with pytest.raises(ValueError):
        m.confidences[0, 0, 0] = 1.0
