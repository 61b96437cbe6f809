"""Loading the trained parsers and parsing instructions: the API the execution phase calls.

    parser = load_parsers()                      # shipped checkpoints, or load_parsers(dir)
    r = parser.parse('Walk to the counter.', 'Pick up the apple on the counter.')
    r.is_navigation, r.subgoal_type, r.target, r.container   # True GotoLocation Apple CounterTop
    r.candidates   # the target parser's ranked (target, container) pairs, the prediction first
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch

from . import checkpoint
from .labels import NAVIGATION
from .model import ParserNet
from .tokenizer import PAD_ID, Vocabulary, tokenize

NAV_CLASSES: tuple[str, ...] = ('other', NAVIGATION)
CANDIDATES = 5  # ranked (target, container) pairs in a ParseResult
CANDIDATE_BEAM = 8  # beam width of the search for them


def batch_inputs(vocab: Vocabulary, texts: Sequence[str], next_texts: Sequence[str] | None,
                 max_len: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Padded ids and segments [B, L] for instructions (and their next instructions)."""
    rows = [vocab.encode_pair(t, None if next_texts is None else next_texts[k], max_len)
            for k, t in enumerate(texts)]
    length = max(len(ids) for ids, _ in rows)
    ids = torch.full((len(rows), length), PAD_ID, dtype=torch.long)
    segs = torch.zeros((len(rows), length), dtype=torch.long)
    for k, (row_ids, row_segs) in enumerate(rows):
        ids[k, :len(row_ids)] = torch.tensor(row_ids)
        segs[k, :len(row_segs)] = torch.tensor(row_segs)
    return ids, segs


@dataclass(frozen=True)
class TargetCandidate:
    """One (target, container) reading of a navigation instruction with its model probability
    ``p(container) p(target | container)``."""

    target: str
    container: str
    probability: float


@dataclass(frozen=True)
class ParseResult:
    """What the parsers say about one instruction (and the next one).

    Confidences are model probabilities: of the is-navigation decision, of the subgoal type given
    it, of the container, and of the target given the container. Target and container are
    predicted for every instruction; they are meaningful when ``is_navigation``.

    ``candidates``: the most probable (target, container) pairs, best first; the first is
    ``(target, container)``. The execution phase falls back on the next ones when its map has no
    sign of the first (a scene-aware choice among readings the language leaves open).
    """

    is_navigation: bool
    navigation_confidence: float
    subgoal_type: str
    subgoal_type_confidence: float
    target: str
    target_confidence: float
    container: str
    container_confidence: float
    candidates: tuple[TargetCandidate, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class LoadedParser:
    """One trained ParserNet with its vocabulary and class names."""

    def __init__(self, model: ParserNet, vocab: Vocabulary, step_names: list[list[str]],
                 meta: dict[str, Any], uses_next: bool) -> None:
        self.model, self.vocab, self.step_names, self.meta = model, vocab, step_names, meta
        self.uses_next = uses_next

    def _batches(self, texts: Sequence[str], next_texts: Sequence[str] | None,
                 batch_size: int) -> Iterator[tuple[torch.Tensor, torch.Tensor]]:
        """Padded model inputs (ids, segments) of consecutive chunks of the inputs."""
        self.model.eval()
        for start in range(0, len(texts), batch_size):
            chunk = list(texts[start:start + batch_size])
            nxt = None
            if self.uses_next:
                nxt = list((next_texts or [''] * len(texts))[start:start + batch_size])
            yield batch_inputs(self.vocab, chunk, nxt, self.model.config.max_len)

    def predict(self, texts: Sequence[str], next_texts: Sequence[str] | None = None,
                batch_size: int = 256) -> list[list[tuple[str, float]]]:
        """Per input, (class name, probability) of every decoding step."""
        out: list[list[tuple[str, float]]] = []
        for ids, segs in self._batches(texts, next_texts, batch_size):
            labels, probs = self.model.predict(ids, segs)
            for row_l, row_p in zip(labels.tolist(), probs.tolist(), strict=True):
                out.append([(self.step_names[s][c], p)
                            for s, (c, p) in enumerate(zip(row_l, row_p, strict=True))])
        return out

    def ranked(self, texts: Sequence[str], next_texts: Sequence[str] | None = None,
               keep: int = CANDIDATES, beam: int = CANDIDATE_BEAM, batch_size: int = 256
               ) -> list[list[tuple[list[str], float]]]:
        """Per input, the ``keep`` most probable label sequences (class names per step) with
        their joint probabilities, best first (beam search of width ``beam``)."""
        out: list[list[tuple[list[str], float]]] = []
        for ids, segs in self._batches(texts, next_texts, batch_size):
            labels, probs = self.model.beam_search(ids, segs, beam=beam, keep=keep)
            for row_l, row_p in zip(labels.tolist(), probs.prod(-1).tolist(), strict=True):
                out.append([([self.step_names[s][c] for s, c in enumerate(seq)], p)
                            for seq, p in zip(row_l, row_p, strict=True)])
        return out

    def candidates(self, texts: Sequence[str], next_texts: Sequence[str] | None = None,
                   keep: int = CANDIDATES,
                   best: Sequence[list[tuple[str, float]]] | None = None
                   ) -> list[tuple[TargetCandidate, ...]]:
        """Target parser only: ranked (target, container) pairs per input, the :meth:`predict`
        pair first (``best``, when already computed), the others from a wider beam."""
        best = self.predict(texts, next_texts) if best is None else best
        out = []
        for top, more in zip(best, self.ranked(texts, next_texts, keep), strict=True):
            (container, p_c), (target, p_t) = top
            first = TargetCandidate(target, container, p_c * p_t)
            rest = [TargetCandidate(seq[1], seq[0], p) for seq, p in more
                    if (seq[1], seq[0]) != (target, container)]
            out.append((first, *rest)[:keep])
        return out


class InstructionParser:
    """The subgoal parser and the target object parser together."""

    def __init__(self, subgoal: LoadedParser, target: LoadedParser) -> None:
        self.subgoal, self.target = subgoal, target

    def parse(self, instruction: str, next_instruction: str = '') -> ParseResult:
        """Parse one instruction; raises ValueError for empty or non-text input."""
        return self.parse_batch([(instruction, next_instruction)])[0]

    def parse_batch(self, pairs: Sequence[tuple[str, str]]) -> list[ParseResult]:
        """Parse (instruction, next instruction) pairs."""
        for instruction, next_instruction in pairs:
            check_instruction(instruction, 'instruction')
            if not isinstance(next_instruction, str):
                raise ValueError(f'next_instruction must be text, not {type(next_instruction)}')
        texts = [p[0] for p in pairs]
        subgoals = self.subgoal.predict(texts)
        next_texts = [p[1] for p in pairs]
        targets = self.target.predict(texts, next_texts)
        candidates = self.target.candidates(texts, next_texts, best=targets)
        results = []
        for (nav, sub_type), (container, target), ranked in zip(subgoals, targets, candidates,
                                                                strict=True):
            results.append(ParseResult(
                is_navigation=nav[0] == NAVIGATION, navigation_confidence=nav[1],
                subgoal_type=sub_type[0], subgoal_type_confidence=sub_type[1],
                target=target[0], target_confidence=target[1],
                container=container[0], container_confidence=container[1],
                candidates=ranked))
        return results


def check_instruction(text: object, what: str = 'instruction') -> str:
    """The text itself if it is a non-empty string with at least one word, else ValueError."""
    if not isinstance(text, str):
        raise ValueError(f'{what} must be text, not {type(text).__name__}')
    if not text.strip():
        raise ValueError(f'{what} is empty')
    if not tokenize(text):
        raise ValueError(f'{what} has no words (letters or digits): {text!r}')
    return text


def load_parsers(checkpoint_dir: str | Path | None = None) -> InstructionParser:
    """Both trained parsers from a checkpoint directory (default: the shipped checkpoints)."""
    torch.set_num_threads(min(torch.get_num_threads(), 2))
    sub = LoadedParser(*checkpoint.load(checkpoint_dir, checkpoint.SUBGOAL_NAME), uses_next=False)
    tgt = LoadedParser(*checkpoint.load(checkpoint_dir, checkpoint.TARGET_NAME), uses_next=True)
    return InstructionParser(sub, tgt)
