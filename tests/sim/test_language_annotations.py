"""Language: an instruction per subgoal, varied phrasing, spatial hints from the expert's path,
and phrasings that only the unseen splits use."""

from __future__ import annotations

import numpy as np
import pytest

from amslam_sim.benchmark import registry as benchmark
from amslam_sim.language.annotations import (
    GOALS,
    UNSEEN_ONLY_PHRASES,
    add_noise,
    annotate,
    contains_phrase,
    unseen_only_phrases_in,
)
from amslam_sim.language.lexicon import NAMES, SLICE_NAMES, names, plural
from amslam_sim.language.spatial_hints import bearing, route
from amslam_sim.world.scene import Pose

pytestmark = pytest.mark.slow


@pytest.fixture(scope='module')
def generated() -> list:
    out = []
    for split, indices in (('train', range(0, 16, 2)), ('valid_unseen', range(0, 24, 3))):
        provider = benchmark.provider_for(split)
        out += [provider.generated(split, i, 0) for i in indices]
    return out


def _all_bank_texts() -> list[tuple[str, bool]]:
    import amslam_sim.language.annotations as lang

    texts: list[tuple[str, bool]] = []
    for value in vars(lang).values():
        if isinstance(value, dict):
            banks = list(value.values())
        elif isinstance(value, tuple) and value and isinstance(value[0], tuple) \
                and len(value[0]) == 2 and isinstance(value[0][1], bool):
            banks = [value]
        else:
            continue
        for bank in banks:
            if isinstance(bank, tuple):
                texts += [t for t in bank if isinstance(t, tuple) and len(t) == 2
                          and isinstance(t[1], bool)]
    return texts


def test_seen_templates_and_names_hold_no_unseen_only_phrase() -> None:
    texts = _all_bank_texts()
    assert len(texts) > 100 and any(only for _, only in texts)
    for text, only in texts:
        if not only:
            assert not unseen_only_phrases_in(text.replace('{', ' ').replace('}', ' ')), text
    for object_type, (seen, _unseen) in NAMES.items():
        for name in seen:
            assert not unseen_only_phrases_in(name), (object_type, name)
            assert not unseen_only_phrases_in(plural(name)), (object_type, name)
    for pieces in SLICE_NAMES.values():
        assert not any(unseen_only_phrases_in(n) for n in pieces)
    # Every unseen-only template carries one of the listed phrases.
    for text, only in texts:
        if only:
            assert unseen_only_phrases_in(text), f'unseen-only template without a marker: {text}'


def test_every_subgoal_has_an_instruction(generated) -> None:
    for got in generated:
        task = got.task
        assert len(task.instructions) == len(task.subgoals)
        for sg, text in zip(task.subgoals, task.instructions, strict=True):
            assert sg.instruction == text and len(text.split()) >= 2, (sg, text)


def _mentions(text: str, object_type: str) -> bool:
    return any(contains_phrase(text, n) or contains_phrase(text, plural(n))
               for n in names(object_type, True))


def test_instruction_i_describes_subgoal_i(generated) -> None:
    hits = total = 0
    for got in generated:
        for sg in got.task.subgoals:
            wanted = [t for t in (sg.target, sg.container, sg.receptacle) if t]
            total += 1
            hits += any(_mentions(sg.instruction, t) for t in wanted)
    assert hits >= 0.9 * total, f'{hits} of {total} instructions name their subgoal\'s object'


def test_unseen_only_phrasings_never_appear_in_seen_splits(generated) -> None:
    found_unseen = 0
    for got in generated:
        for k in range(12):
            for split in ('train', 'valid_seen'):
                goal, texts = annotate(split, got.task, got.demo, got.scene,
                                       np.random.default_rng(k))
                for text in (goal, *texts):
                    assert not unseen_only_phrases_in(text), (split, text)
            goal, texts = annotate('test_unseen', got.task, got.demo, got.scene,
                                   np.random.default_rng(k))
            found_unseen += sum(bool(unseen_only_phrases_in(t)) for t in (goal, *texts))
    assert found_unseen > 20, 'the unseen splits should use their own phrasings'


def test_unseen_split_tasks_use_unseen_phrasings(generated) -> None:
    unseen = [got for got in generated if got.task.split == 'valid_unseen']
    texts = [t for got in unseen for t in (got.task.goal_text, *got.task.instructions)]
    assert any(unseen_only_phrases_in(t) for t in texts)
    seen = [t for got in generated if got.task.split == 'train'
            for t in (got.task.goal_text, *got.task.instructions)]
    assert not any(unseen_only_phrases_in(t) for t in seen)


def test_annotations_vary_and_are_deterministic(generated) -> None:
    got = generated[0]
    a = annotate('train', got.task, got.demo, got.scene, np.random.default_rng(5))
    b = annotate('train', got.task, got.demo, got.scene, np.random.default_rng(5))
    assert a == b
    variants = {annotate('train', got.task, got.demo, got.scene, np.random.default_rng(k))[1][0]
                for k in range(20)}
    assert len(variants) >= 8


def test_navigation_instructions_carry_spatial_hints(generated) -> None:
    goto = [sg.instruction.lower() for got in generated for sg in got.task.subgoals
            if sg.type == 'GotoLocation']
    turns = sum(any(w in t for w in ('left', 'right', 'around')) for t in goto)
    near = sum(any(w in t for w in (' by the ', ' next to the ', ' near the ', ' beside the '))
               for t in goto)
    assert turns >= 0.4 * len(goto) and near >= 1


def test_goal_banks_cover_every_task_type() -> None:
    from amslam_common.vocabulary import TASK_TYPES

    assert set(GOALS) == set(TASK_TYPES)


def test_route_compresses_the_expert_path() -> None:
    actions = ['RotateLeft', 'MoveAhead', 'MoveAhead', 'MoveAhead', 'RotateRight', 'RotateRight',
               'MoveAhead', 'LookDown', 'RotateRight']
    assert route(actions) == [('turn', 'left'), ('walk', 3), ('turn', 'around'), ('walk', 1),
                              ('turn', 'right')]
    assert route(['RotateLeft', 'RotateRight', 'MoveAhead']) == [('walk', 1)]
    assert route(['LookUp']) == []


def test_bearing_uses_the_agent_frame() -> None:
    facing_north = Pose(0, 0, 0, 30)
    assert bearing(facing_north, 0.0, 2.0) == 'ahead'
    assert bearing(facing_north, 2.0, 0.0) == 'right'
    assert bearing(facing_north, -2.0, 0.5) == 'left'
    assert bearing(facing_north, 0.2, -2.0) == 'behind'
    facing_east = Pose(0, 0, 90, 30)
    assert bearing(facing_east, 0.0, 2.0) == 'left'
    assert bearing(facing_east, 2.0, 0.0) == 'ahead'


def test_noise_is_occasional() -> None:
    rng = np.random.default_rng(0)
    text = 'Walk forward, then turn left towards the refrigerator.'
    out = [add_noise(text, rng) for _ in range(400)]
    changed = sum(o != text for o in out)
    assert 20 < changed < 120


def test_unseen_only_list_is_not_empty() -> None:
    assert 'icebox' in UNSEEN_ONLY_PHRASES and 'make your way' in UNSEEN_ONLY_PHRASES
