"""Action augmentation on the paper's appendix example, and its properties."""

import pytest

from amslam_common.map_frame import START_POSE, step_pose
from amslam_exploration.augmentation import (
    SHORT_NAMES,
    ActionAugmenter,
    action_names,
    augment,
    inject_rotations,
    policy_mask,
    zigzag,
)

PAPER_LINE1 = 'Move, Right, Move, Right, Right, Right, Right, Move, Left'
PAPER_LINE2 = ('Down, Up, Up, Move, Down, Down, Right, Up, Up, Move, Down, Down, Right, Up, Up, '
               'Right, Down, Down, Right, Up, Up, Right, Down, Down, Move, Up, Up, Left, Down, '
               'Down')
# Bold (injected) in the paper: the first three, then every LookUp / LookDown.
PAPER_POLICY_INPUT = 'Move, Right, Move, Move, Left'


def names(text):
    return [SHORT_NAMES[t.strip()] for t in text.split(',')]


def test_rotation_injection_gives_the_papers_first_line():
    out = inject_rotations(names(PAPER_POLICY_INPUT))
    assert action_names(out) == names(PAPER_LINE1)
    assert [a.injected for a in out] == [False, False, False, True, True, True, True, False,
                                         False]
    # The count is over all policy MoveAheads, not consecutive ones: Move, Move, Move, Left
    # spins after the 2nd Move, which is not the paper's first line.
    other = action_names(inject_rotations(names('Move, Move, Move, Left')))
    assert other == names('Move, Move, Right, Right, Right, Right, Move, Left')
    assert other != names(PAPER_LINE1)
    # Four moves: two spins.
    four = inject_rotations(['MoveAhead'] * 4)
    assert sum(a.injected for a in four) == 8


def test_zigzag_gives_the_papers_second_line():
    out = zigzag(names(PAPER_LINE1))
    assert action_names(out) == names(PAPER_LINE2)
    # Injected: everything that is a LookUp / LookDown (the paper's bold), here.
    assert [a.injected for a in out] == [n in ('LookUp', 'LookDown') for n in names(PAPER_LINE2)]
    assert out[0].kind == 'initial'


def test_full_augmentation_and_mask():
    out = augment(names(PAPER_POLICY_INPUT))
    assert action_names(out) == names(PAPER_LINE2)
    mask = policy_mask(out)
    assert [a for a, m in zip(action_names(out), mask, strict=True) if m] == names(
        PAPER_POLICY_INPUT)
    # The spin's rotations are injected even though they are exploration actions.
    spins = [a for a in out if a.kind == 'spin']
    assert len(spins) == 4 and all(a.action == 'RotateRight' for a in spins)


def test_streaming_equals_offline():
    policy = names('Move, Right, Move, Move, Left, Move, Move, Left, Move, Right, Move')
    aug = ActionAugmenter()
    stream = aug.start()
    for a in policy:
        stream += aug.expand(a)
    assert stream == augment(policy)
    aug.reset()
    assert aug.start() == augment([])


def test_every_pose_is_seen_at_three_horizons():
    policy = names('Move, Right, Move, Move, Left, Move, Left, Left, Move, Move')
    pose, h = START_POSE, 30
    seen = {pose: {h}}
    for a in augment(policy):
        if a.action == 'LookUp':
            h -= 15
        elif a.action == 'LookDown':
            h += 15
        else:
            pose = step_pose(pose, a.action)
        assert 15 <= h <= 45
        seen.setdefault(pose, set()).add(h)
    assert all(hs == {15, 30, 45} for hs in seen.values())
    assert len(seen) >= 8


def test_stop_gets_no_injection_and_switches():
    aug = ActionAugmenter()
    aug.start()
    assert action_names(aug.expand('Stop')) == ['Stop']
    assert action_names(aug.expand('MoveAhead')) == ['MoveAhead', 'LookDown', 'LookDown']
    no_zz = ActionAugmenter(use_zigzag=False)
    assert no_zz.start() == []
    no_zz.expand('MoveAhead')
    assert action_names(no_zz.expand('MoveAhead')) == ['MoveAhead'] + ['RotateRight'] * 4
    no_spin = ActionAugmenter(spin_rotations=0, use_zigzag=False)
    assert action_names(no_spin.expand('MoveAhead') + no_spin.expand('MoveAhead')) == [
        'MoveAhead', 'MoveAhead']
    with pytest.raises(ValueError):
        aug.expand('LookUp')
