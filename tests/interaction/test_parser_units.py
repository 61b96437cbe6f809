"""Tokenizer, network, training schedule and keyword baseline of the parsers (no data needed)."""

from __future__ import annotations

import io
import itertools

import pytest
import torch

from amslam_common.progress import Progress
from amslam_interaction.parsers import check_instruction
from amslam_interaction.parsers.baseline import KeywordParser
from amslam_interaction.parsers.model import ParserConfig, ParserNet
from amslam_interaction.parsers.tokenizer import (
    CLS_ID,
    PAD_ID,
    SEP_ID,
    SPECIALS,
    UNK,
    UNK_ID,
    Vocabulary,
    singular,
    tokenize,
)
from amslam_interaction.parsers.training import Task, TrainSettings, fit, lr_factor

TEXTS = ['Turn left and walk to the counter.', 'Pick up the apple on the counter.',
         'Walk to the fridge, then turn right.', 'Put the apple in the fridge.']


def test_tokenize_normalises_case_and_punctuation() -> None:
    assert tokenize("Turn LEFT, walk 2 steps to the fridge's door!") == [
        'turn', 'left', 'walk', '2', 'steps', 'to', 'the', 'fridge', 's', 'door']
    assert tokenize('  ...  ') == []


def test_folded_scheme_singular_and_compounds() -> None:
    text = 'Put the Knives on the countertops by the NightStand, the glasses and two boxes.'
    assert tokenize(text, 'folded') == [
        'put', 'the', 'knife', 'on', 'the', 'counter', 'top', 'by', 'the', 'night', 'stand',
        'the', 'glass', 'and', 'two', 'box']
    assert tokenize('Turn towards the TVStand and the tv stand', 'folded') == [
        'turn', 'toward', 'the', 'tv', 'stand', 'and', 'the', 'tv', 'stand']
    for word, single in (('apples', 'apple'), ('batteries', 'battery'), ('dishes', 'dish'),
                         ('glass', 'glass'), ('bus', 'bus'), ('this', 'this'), ('was', 'was'),
                         ('keys', 'key'), ('tomatoes', 'tomato'), ('its', 'its')):
        assert singular(word) == single, word
    assert tokenize(text) == tokenize(text, 'words')
    with pytest.raises(ValueError):
        tokenize(text, 'stemmed')


def test_vocabulary_keeps_its_scheme() -> None:
    vocab = Vocabulary.build(['the countertops', 'a counter top'], min_count=2, scheme='folded')
    assert vocab.scheme == 'folded'
    assert vocab.tokens[4:] == ['counter', 'top']
    assert vocab.encode('Countertop') == vocab.encode('counter tops')
    assert Vocabulary(list(vocab.tokens), 'folded').encode('countertop') == vocab.encode(
        'countertop')
    with pytest.raises(ValueError):
        Vocabulary(list(vocab.tokens), 'stemmed')


def test_vocabulary_round_trip_and_unknown_words() -> None:
    vocab = Vocabulary.build(TEXTS, min_count=1)
    assert tuple(vocab.tokens[:4]) == SPECIALS
    for text in TEXTS:
        assert vocab.decode(vocab.encode(text)) == tokenize(text)
    ids = vocab.encode('Walk to the toaster quickly')
    assert vocab.decode(ids) == ['walk', 'to', 'the', UNK, UNK]
    assert ids[3] == ids[4] == UNK_ID
    # min_count drops words seen once; the most frequent word comes first after the specials.
    twice = Vocabulary.build(TEXTS, min_count=2)
    assert 'apple' in twice and 'left' not in twice
    assert twice.tokens[4] == 'the'
    rebuilt = Vocabulary(list(vocab.tokens))
    assert rebuilt.encode(TEXTS[0]) == vocab.encode(TEXTS[0])
    with pytest.raises(ValueError):
        Vocabulary(['a', 'b'])


def test_encode_pair_layout_and_truncation() -> None:
    vocab = Vocabulary.build(TEXTS, min_count=1)
    ids, segs = vocab.encode_pair('walk to the counter', 'pick up the apple')
    assert ids[0] == CLS_ID and ids.count(SEP_ID) == 2 and ids[-1] == SEP_ID
    assert segs == [0] * 6 + [1] * 5
    long_a, long_b = ' '.join(['the'] * 100), ' '.join(['apple'] * 100)
    ids, segs = vocab.encode_pair(long_a, long_b, max_len=20)
    assert len(ids) == len(segs) == 20
    assert ids.count(vocab.id('apple')) >= 8 and ids.count(vocab.id('the')) >= 8
    short_a = 'walk'
    ids, _ = vocab.encode_pair(short_a, long_b, max_len=20)
    assert ids.count(vocab.id('apple')) == 20 - 4
    ids, segs = vocab.encode_pair(long_a, max_len=10)
    assert len(ids) == 10 and set(segs) == {0} and ids[-1] == SEP_ID


def _tiny(steps: list[int]) -> ParserNet:
    torch.manual_seed(0)
    model = ParserNet(ParserConfig(vocab_size=30, step_classes=steps, d_model=16, n_heads=2,
                                   n_layers=1, d_ff=32, dropout=0.0, max_len=16))
    return model.eval()


def test_predict_finds_the_most_probable_label_pair() -> None:
    model = _tiny([4, 5])
    ids = torch.randint(4, 30, (6, 9))
    ids[:, 0], ids[3, 6:] = CLS_ID, PAD_ID
    segs = torch.zeros_like(ids)
    labels, probs = model.predict(ids, segs, beam=4)
    with torch.no_grad():
        memory, pad = model.encode(ids, segs)
    for b in range(ids.shape[0]):
        joint = {}
        for c, t in itertools.product(range(4), range(5)):
            prev = torch.tensor([[c, 0]])
            with torch.no_grad():
                lg = model.decode(memory[b:b + 1], pad[b:b + 1], prev[:, :1])
            p_c, p_t = lg[0].softmax(-1)[0, c], lg[1].softmax(-1)[0, t]
            joint[(c, t)] = (float(p_c * p_t), float(p_c), float(p_t))
        best = max(joint, key=lambda k: joint[k][0])
        assert tuple(labels[b].tolist()) == best
        assert probs[b].tolist() == pytest.approx(list(joint[best][1:]), rel=1e-4)
    # The target step is conditioned on the container: other containers change its output.
    lg_a = model.decode(memory, pad, torch.zeros(6, 1, dtype=torch.long))[1]
    lg_b = model.decode(memory, pad, torch.full((6, 1), 3, dtype=torch.long))[1]
    assert not torch.allclose(lg_a, lg_b)


def test_beam_search_keeps_the_k_most_probable_label_pairs() -> None:
    model = _tiny([4, 5])
    ids = torch.randint(4, 30, (3, 7))
    ids[:, 0] = CLS_ID
    segs = torch.zeros_like(ids)
    labels, probs = model.beam_search(ids, segs, beam=4, keep=6)
    assert labels.shape == (3, 6, 2) and probs.shape == (3, 6, 2)
    with torch.no_grad():
        memory, pad = model.encode(ids, segs)
    for b in range(3):
        joint = {}
        for c in range(4):  # beam 4 covers every container: the search is exhaustive here
            with torch.no_grad():
                lg = model.decode(memory[b:b + 1], pad[b:b + 1], torch.tensor([[c]]))
            for t in range(5):
                joint[(c, t)] = float(lg[0].softmax(-1)[0, c] * lg[1].softmax(-1)[0, t])
        best6 = sorted(joint, key=joint.get, reverse=True)[:6]
        assert [tuple(x) for x in labels[b].tolist()] == best6
        assert probs[b].prod(-1).tolist() == pytest.approx([joint[k] for k in best6], rel=1e-4)
    top, _ = model.predict(ids, segs, beam=4)
    assert top.tolist() == labels[:, 0].tolist()


def test_padding_does_not_change_predictions() -> None:
    model = _tiny([3, 2])
    ids = torch.tensor([[CLS_ID, 5, 6, 7, SEP_ID]])
    padded = torch.cat([ids, torch.full((1, 4), PAD_ID)], dim=1)
    la, pa = model.predict(ids, torch.zeros_like(ids))
    lb, pb = model.predict(padded, torch.zeros_like(padded))
    assert la.tolist() == lb.tolist()
    assert pa[0].tolist() == pytest.approx(pb[0].tolist(), rel=1e-5)


def test_lr_schedule_constant_then_linear_to_zero() -> None:
    assert [lr_factor(s, 100) for s in (0, 25, 49, 50, 75, 100)] == [1, 1, 1, 1, 0.5, 0]


class _Row:
    def __init__(self, text: str, nav: bool, kind: str) -> None:
        self.text, self.is_navigation, self.subgoal_type = text, nav, kind


@pytest.mark.slow
def test_fit_learns_a_small_task_and_keeps_the_best_epoch() -> None:
    rows = [_Row(f'walk to the {w}', True, 'GotoLocation') for w in ('sink', 'fridge', 'desk')]
    rows += [_Row(f'pick up the {w}', False, 'PickupObject') for w in ('apple', 'mug', 'pen')]
    rows *= 16
    vocab = Vocabulary.build((r.text for r in rows), min_count=1)
    task = Task('toy', [['other', 'GotoLocation'], ['GotoLocation', 'PickupObject']], False)
    scores = iter([0.2, 0.9, 0.5])
    seen = []

    def select(parser):
        out = parser.predict(['walk to the desk', 'pick up the pen'])
        seen.append(out)
        return next(scores), {}

    settings = TrainSettings(epochs=3, batch_size=8, lr=3e-3, word_dropout=0.0,
                             model={'d_model': 32, 'n_heads': 2, 'n_layers': 1, 'd_ff': 64})
    model, info = fit(task, rows, vocab, select, settings, label='toy')
    assert info['best_epoch'] == 2 and len(info['history']) == 3
    final = [r[1][0] for r in seen[-1]]
    assert final == ['GotoLocation', 'PickupObject']
    assert not model.training


def test_progress_bar_draws_to_its_stream() -> None:
    stream = io.StringIO()
    bar = Progress(4, 'x', width=4, stream=stream, min_interval_s=0)
    for _ in range(4):
        bar.update(1, 'loss 1.0')
    bar.close()
    assert '[####] 100% 4/4' in stream.getvalue() and stream.getvalue().endswith('\n')


def test_check_instruction_rejects_bad_input() -> None:
    assert check_instruction('Walk to the sink.') == 'Walk to the sink.'
    for bad in ('', '   ', '?!', None, 3):
        with pytest.raises(ValueError):
            check_instruction(bad)


OBJECTS = ['Apple', 'CounterTop', 'Fridge', 'Microwave', 'SinkBasin', 'DeskLamp', 'FloorLamp',
           'Knife', 'ButterKnife', 'SideTable', 'Bowl', 'DiningTable', 'AlarmClock']
RECEPTACLES = ['CounterTop', 'Fridge', 'Microwave', 'SinkBasin', 'SideTable', 'Bowl',
               'DiningTable']


def test_keyword_baseline() -> None:
    kw = KeywordParser(OBJECTS, RECEPTACLES)
    assert kw.mentions('Walk to the night stand, left of the alarm clock') == [
        'SideTable', 'AlarmClock']
    assert kw.mentions('the butter knife and the knife') == ['ButterKnife', 'Knife']
    assert kw.subgoal_type('Turn left and walk to the counter.') == 'GotoLocation'
    assert kw.subgoal_type('Pick up the apple from the counter.') == 'PickupObject'
    assert kw.subgoal_type('Put the apple in the fridge.') == 'PutObject'
    assert kw.subgoal_type('Chill the apple in the fridge.') == 'CoolObject'
    assert kw.subgoal_type('Turn on the lamp.') == 'ToggleObject'
    assert kw.target('Walk to the counter.', 'Pick up the apple on the counter.') == (
        'Apple', 'CounterTop')
    assert kw.target('Go to the fridge.', 'Put the apple in the fridge.') == ('Fridge', 'None')
    assert kw.target('Go to the microwave.', 'Heat the apple.') == ('Microwave', 'None')
    assert kw.target('Go to the tall lamp.', 'Turn on the floor lamp.') == ('FloorLamp', 'None')
