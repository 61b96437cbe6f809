"""The object interaction transformer on a tiny random model: shapes, what each token may attend
to, the collate of recorded subgoals, and the closed-loop policy's start / next_step / done
contract (no dataset, no simulator)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from amslam_interaction.interaction_policy import (
    ClosedLoopPolicy,
    InteractionContext,
    InteractionPlanError,
    InteractionStep,
)
from amslam_interaction.interaction_transformer.data import Subgoals, make_batch, previous
from amslam_interaction.interaction_transformer.features import (
    ACTION_INDEX,
    ACTIONS,
    END_INDEX,
    MAX_SUBGOAL_STEPS,
    NO_TYPE,
    START,
    TYPE_INDEX,
    TYPES,
    encode_language,
    prepare_frame,
)
from amslam_interaction.interaction_transformer.model import (
    InteractionTransformer,
    TransformerConfig,
)
from amslam_interaction.interaction_transformer.policy import (
    TransformerInteractionPolicy,
    ranked_types,
)
from amslam_interaction.interaction_transformer.training import (
    TrainSettings,
    jitter,
    losses,
    lr_factor,
    parse_overrides,
    score,
)
from amslam_interaction.parsers.tokenizer import Vocabulary
from amslam_interaction.subgoal_source import Subgoal

SIZE = 32
TEXTS = ['pick up the apple from the table', 'put the apple in the fridge',
         'turn on the lamp', 'pick up the knife', 'slice the apple with the knife']


def tiny_config(vocab_size: int) -> TransformerConfig:
    return TransformerConfig(vocab_size=vocab_size, d_model=32, n_heads=2, n_layers=2, d_ff=64,
                             dropout=0.0, frame_size=SIZE, cnn_widths=(8, 8, 16, 16))


@pytest.fixture(scope='module')
def vocab() -> Vocabulary:
    return Vocabulary.build(TEXTS, 1, 'folded')


@pytest.fixture(scope='module')
def model(vocab: Vocabulary) -> InteractionTransformer:
    torch.manual_seed(0)
    torch.set_num_threads(1)
    return InteractionTransformer(tiny_config(len(vocab))).eval()


def tiny_subgoals(n_records: int = 3, seed: int = 0) -> Subgoals:
    """Records of 2, 3, 4, ... steps, the last one End."""
    rng = np.random.default_rng(seed)
    lengths = np.arange(2, 2 + n_records, dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
    n = int(lengths.sum())
    frame = rng.integers(0, 256, size=(n, SIZE, SIZE, 3), dtype=np.uint8)
    action = rng.integers(0, END_INDEX, size=n).astype(np.int64)
    object_type = rng.integers(0, len(TYPES), size=n).astype(np.int64)
    for s, length in zip(starts, lengths, strict=True):
        action[s + length - 1] = END_INDEX
        object_type[s + length - 1] = NO_TYPE
    meta = [{'type': 'PickupObject', 'floor_plan': f'FloorPlan{r + 1}',
             'instructions': TEXTS[r % len(TEXTS):r % len(TEXTS) + 2]} for r in range(n_records)]
    return Subgoals(frame, action, object_type, starts, lengths, meta)


def inputs(vocab: Vocabulary, b: int = 2, t: int = 4, seed: int = 0
           ) -> tuple[torch.Tensor, ...]:
    g = torch.Generator().manual_seed(seed)
    ids = [encode_language(vocab, TEXTS[k]) for k in range(b)]
    width = max(len(i) for i in ids) + 3
    words = torch.tensor([i + [0] * (width - len(i)) for i in ids])
    frames = torch.randint(0, 256, (b, t, SIZE, SIZE, 3), generator=g, dtype=torch.uint8)
    prev_a = torch.randint(0, END_INDEX, (b, t), generator=g)
    prev_a[:, 0] = START
    prev_t = torch.randint(0, len(TYPES), (b, t), generator=g)
    prev_t[:, 0] = NO_TYPE
    steps = torch.ones(b, t, dtype=torch.bool)
    return words, frames, prev_a, prev_t, steps


def test_features_tables() -> None:
    assert ACTIONS[END_INDEX] == 'End' and len(ACTIONS) == START and len(TYPES) == NO_TYPE
    assert len(set(ACTIONS)) == len(ACTIONS)
    rgb = np.full((300, 300, 3), 7, np.uint8)
    assert prepare_frame(rgb, SIZE).shape == (SIZE, SIZE, 3)
    with pytest.raises(ValueError):
        prepare_frame(np.zeros((4, 4), np.uint8), SIZE)


def test_shapes(model: InteractionTransformer, vocab: Vocabulary) -> None:
    words, frames, prev_a, prev_t, steps = inputs(vocab, b=3, t=5)
    with torch.no_grad():
        actions, types = model(words, frames, prev_a, prev_t, steps)
        hidden = model.encode(words, frames, prev_a, prev_t, steps)
    assert actions.shape == (3, 5, len(ACTIONS))
    assert types.shape == (3, 5, len(TYPES))
    assert hidden.shape == (3, 5, model.config.d_model)
    assert torch.isfinite(actions).all() and torch.isfinite(types).all()


def test_steps_are_causal(model: InteractionTransformer, vocab: Vocabulary) -> None:
    """Changing step 3's frame and past action changes nothing at steps 0..2."""
    words, frames, prev_a, prev_t, steps = inputs(vocab, b=1, t=5)
    frames2, prev_a2 = frames.clone(), prev_a.clone()
    frames2[:, 3:] = 255 - frames2[:, 3:]
    prev_a2[:, 3] = (prev_a2[:, 3] + 1) % END_INDEX
    with torch.no_grad():
        a1, t1 = model(words, frames, prev_a, prev_t, steps)
        a2, t2 = model(words, frames2, prev_a2, prev_t, steps)
    assert torch.allclose(a1[:, :3], a2[:, :3], atol=1e-5)
    assert torch.allclose(t1[:, :3], t2[:, :3], atol=1e-5)
    assert not torch.allclose(a1[:, 3], a2[:, 3], atol=1e-5)


def test_steps_read_the_instruction(model: InteractionTransformer, vocab: Vocabulary) -> None:
    words, frames, prev_a, prev_t, steps = inputs(vocab, b=1, t=3)
    other_ids = encode_language(vocab, TEXTS[2])
    other = torch.tensor([other_ids + [0] * (words.shape[1] - len(other_ids))])
    with torch.no_grad():
        a1, _ = model(words, frames, prev_a, prev_t, steps)
        a2, _ = model(other, frames, prev_a, prev_t, steps)
    assert not torch.allclose(a1, a2, atol=1e-5)


def test_padding_changes_nothing(model: InteractionTransformer, vocab: Vocabulary) -> None:
    """Padded words and padded steps after the real ones leave the real steps' logits alone."""
    words, frames, prev_a, prev_t, steps = inputs(vocab, b=1, t=3)
    n_words = int((words != 0).sum())
    words = words[:, :n_words]
    with torch.no_grad():
        a1, t1 = model(words, frames, prev_a, prev_t, steps)
        pad_words = torch.cat([words, torch.zeros(1, 6, dtype=torch.int64)], 1)
        pad_frames = torch.cat([frames, torch.zeros(1, 2, SIZE, SIZE, 3, dtype=torch.uint8)], 1)
        pad_a = torch.cat([prev_a, torch.full((1, 2), START)], 1)
        pad_t = torch.cat([prev_t, torch.full((1, 2), NO_TYPE)], 1)
        pad_steps = torch.cat([steps, torch.zeros(1, 2, dtype=torch.bool)], 1)
        a2, t2 = model(pad_words, pad_frames, pad_a, pad_t, pad_steps)
    assert torch.allclose(a1, a2[:, :3], atol=1e-4)
    assert torch.allclose(t1, t2[:, :3], atol=1e-4)


def test_type_head_reads_the_given_action(model: InteractionTransformer,
                                          vocab: Vocabulary) -> None:
    words, frames, prev_a, prev_t, steps = inputs(vocab, b=1, t=2)
    with torch.no_grad():
        _, t1 = model(words, frames, prev_a, prev_t, steps, action=torch.zeros(1, 2).long())
        _, t2 = model(words, frames, prev_a, prev_t, steps, action=torch.ones(1, 2).long())
    assert not torch.allclose(t1, t2)


def test_collate_pads_and_shifts_past_actions(vocab: Vocabulary) -> None:
    data = tiny_subgoals(3)
    batch = make_batch(data, vocab, [(0, 0), (2, 1)])
    assert batch.frames.shape == (2, 4, SIZE, SIZE, 3)
    assert batch.steps.tolist() == [[True, True, False, False], [True] * 4]
    s, n = int(data.start[2]), int(data.length[2])
    assert batch.action[1].tolist() == data.action[s:s + n].tolist()
    assert batch.prev_action[1, 0] == START and batch.prev_type[1, 0] == NO_TYPE
    assert batch.prev_action[1, 1:].tolist() == data.action[s:s + n - 1].tolist()
    assert batch.prev_type[1, 1:].tolist() == data.object_type[s:s + n - 1].tolist()
    assert np.array_equal(batch.frames[1].numpy(), data.frame[s:s + n])
    assert batch.action[0, 2:].tolist() == [END_INDEX] * 2  # padding (ignored by the loss)
    assert batch.words[0].tolist()[:len(encode_language(vocab, TEXTS[0]))] == \
        encode_language(vocab, TEXTS[0])
    assert batch.record == [0, 2]
    assert previous([1, 2, 3], [4, 5, 6]) == ([START, 1, 2], [NO_TYPE, 4, 5])


def test_subset_and_floor_plan_split() -> None:
    data = tiny_subgoals(4)
    rest, held = data.split_by_floor_plan({'FloorPlan2'})
    assert len(rest) == 3 and len(held) == 1
    assert held.length.tolist() == [3] and held.start.tolist() == [0]
    s = int(data.start[1])
    assert np.array_equal(held.frame, data.frame[s:s + 3])
    assert len(data.examples()) == sum(len(m['instructions']) for m in data.meta)


def test_one_training_step_and_score(vocab: Vocabulary) -> None:
    torch.manual_seed(0)
    model = InteractionTransformer(tiny_config(len(vocab)))
    data = tiny_subgoals(3)
    batch = make_batch(data, vocab, data.examples())
    loss, parts = losses(model, batch, TrainSettings())
    loss.backward()
    assert torch.isfinite(loss) and set(parts) == {'action', 'type'}
    metrics = score(model, data, vocab, torch.device('cpu'))
    assert metrics['n'] == len(data.examples()) and 0.0 <= metrics['subgoal'] <= 1.0
    assert lr_factor(0.0, 0.03) < 0.1 and lr_factor(1.0, 0.03) == pytest.approx(0.0)
    out = jitter(data.frame[:3], np.random.default_rng(0))
    assert out.shape == data.frame[:3].shape and out.dtype == np.uint8
    settings, overrides = parse_overrides(['batch_size=8', 'model.d_model=64',
                                           'model.cnn_widths=8,8,8,8'])
    assert settings == {'batch_size': 8}
    assert overrides == {'d_model': 64, 'cnn_widths': (8, 8, 8, 8)}
    with pytest.raises(ValueError):
        parse_overrides(['nonsense=1'])


def test_ranked_types_respect_affordance() -> None:
    p = np.full(len(TYPES), 1e-4)
    p[TYPE_INDEX['Fridge']] = 0.6  # not pickupable
    p[TYPE_INDEX['Apple']] = 0.3
    p[TYPE_INDEX['Knife']] = 0.05
    p[TYPE_INDEX['Tomato']] = 0.001
    ranked = ranked_types(p, 'PickupObject')
    assert ranked == ['Apple', 'Knife']
    assert ranked_types(p, 'OpenObject')[0] == 'Fridge'


class _Camera:
    def __init__(self) -> None:
        self.rgb: np.ndarray | None = np.zeros((300, 300, 3), np.uint8)
        self.calls = 0

    def __call__(self) -> np.ndarray | None:
        self.calls += 1
        return self.rgb


def test_policy_contract(model: InteractionTransformer, vocab: Vocabulary) -> None:
    camera = _Camera()
    policy = TransformerInteractionPolicy(model, vocab, camera)
    assert isinstance(policy, ClosedLoopPolicy) and policy.name == 'transformer'
    with pytest.raises(InteractionPlanError):
        policy.plan(Subgoal(1, 'PickupObject', instruction='pick up the apple'),
                    InteractionContext())
    with pytest.raises(InteractionPlanError):
        policy.start(Subgoal(1, 'PickupObject', instruction='  '), InteractionContext())
    policy.start(Subgoal(1, 'PickupObject', instruction='pick up the apple'),
                 InteractionContext())
    with pytest.raises(RuntimeError):
        policy.done(InteractionStep('PickupObject', 'Apple'))
    taken = 0
    for _ in range(MAX_SUBGOAL_STEPS + 2):
        step = policy.next_step()
        assert policy.last_probabilities is not None
        action_p, type_p = policy.last_probabilities
        assert action_p.shape == (len(ACTIONS),) and type_p.shape == (len(TYPES),)
        assert action_p.sum() == pytest.approx(1.0, abs=1e-4)
        if step is None:
            break
        assert step.action in ACTIONS and step.action != 'End'
        assert step.object_type in TYPES and step.object_type not in step.alternatives
        policy.done(step)
        taken += 1
        assert policy._actions[-1] == ACTION_INDEX[step.action]
        assert policy._types[-1] == TYPE_INDEX[step.object_type]
        assert len(policy._frames) == taken
    assert taken <= MAX_SUBGOAL_STEPS - 1
    # a new subgoal forgets the last one's steps
    policy.start(Subgoal(2, 'ToggleObject', instruction='turn on the lamp'),
                 InteractionContext())
    assert policy._actions == [] and policy._frames == []
    camera.rgb = None
    with pytest.raises(InteractionPlanError):
        policy.next_step()


def test_policy_ends_on_end(vocab: Vocabulary) -> None:
    """A model whose action head always says End: next_step answers None at once."""
    torch.manual_seed(0)
    model = InteractionTransformer(tiny_config(len(vocab))).eval()
    with torch.no_grad():
        last = model.action_head[-1]
        assert isinstance(last, torch.nn.Linear)
        last.weight.zero_()
        last.bias.zero_()
        last.bias[END_INDEX] = 10.0
    policy = TransformerInteractionPolicy(model, vocab, _Camera())
    policy.start(Subgoal(1, 'PickupObject', instruction='pick up the apple'),
                 InteractionContext())
    assert policy.next_step() is None
