"""Accuracy of the parsers (learned, or the keyword baseline) on labelled trajectories.

Subgoal metrics are over every aligned instruction; target metrics over the GotoLocation ones
(ground-truth navigation subgoals), with the instruction and the next one as input.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol

from .baseline import KeywordParser
from .inference import InstructionParser, LoadedParser
from .labels import NAVIGATION, NO_CONTAINER, SubgoalExample, TargetExample

METRIC_KEYS: tuple[str, ...] = (
    'subgoal_nav_accuracy', 'subgoal_type_accuracy', 'target_accuracy', 'container_accuracy',
    'target_and_container_accuracy',
)


class Predictor(Protocol):
    def subgoals(self, texts: Sequence[str]) -> list[tuple[bool, str]]: ...
    def targets(self, texts: Sequence[str], next_texts: Sequence[str]
                ) -> list[tuple[str, str]]: ...


class LearnedPredictor:
    """(is_navigation, type) and (target, container) from the trained parsers."""

    def __init__(self, subgoal: LoadedParser | None, target: LoadedParser | None) -> None:
        self.subgoal, self.target = subgoal, target

    @classmethod
    def of(cls, parser: InstructionParser) -> LearnedPredictor:
        return cls(parser.subgoal, parser.target)

    def subgoals(self, texts: Sequence[str]) -> list[tuple[bool, str]]:
        if self.subgoal is None:
            raise ValueError('no subgoal parser')
        return [(nav[0] == NAVIGATION, kind[0]) for nav, kind in self.subgoal.predict(texts)]

    def targets(self, texts: Sequence[str], next_texts: Sequence[str]
                ) -> list[tuple[str, str]]:
        if self.target is None:
            raise ValueError('no target parser')
        return [(target[0], container[0])
                for container, target in self.target.predict(texts, next_texts)]


class BaselinePredictor:
    """The same from keyword matching."""

    def __init__(self, keywords: KeywordParser) -> None:
        self.keywords = keywords

    def subgoals(self, texts: Sequence[str]) -> list[tuple[bool, str]]:
        kinds = [self.keywords.subgoal_type(t) for t in texts]
        return [(k == NAVIGATION, k) for k in kinds]

    def targets(self, texts: Sequence[str], next_texts: Sequence[str]
                ) -> list[tuple[str, str]]:
        return [self.keywords.target(t, n) for t, n in zip(texts, next_texts, strict=True)]


def _mean(flags: Sequence[bool]) -> float:
    return sum(flags) / len(flags) if flags else float('nan')


def subgoal_metrics(predictor: Predictor, rows: Sequence[SubgoalExample]) -> dict[str, float]:
    preds = predictor.subgoals([r.text for r in rows])
    pairs = list(zip(preds, rows, strict=True))
    return {
        'subgoal_nav_accuracy': _mean([p[0] == r.is_navigation for p, r in pairs]),
        'subgoal_type_accuracy': _mean([p[1] == r.subgoal_type for p, r in pairs]),
    }


def target_metrics(predictor: Predictor, rows: Sequence[TargetExample]) -> dict[str, float]:
    preds = predictor.targets([r.text for r in rows], [r.next_text for r in rows])
    tgt = [p[0] == r.target for p, r in zip(preds, rows, strict=True)]
    con = [p[1] == r.container for p, r in zip(preds, rows, strict=True)]
    return {
        'target_accuracy': _mean(tgt),
        'container_accuracy': _mean(con),
        'target_and_container_accuracy': _mean([a and b for a, b in zip(tgt, con, strict=True)]),
    }


def evaluate(predictor: Predictor, subgoal_rows: Sequence[SubgoalExample],
             target_rows: Sequence[TargetExample]) -> dict[str, Any]:
    """All metrics with the sample sizes: ``n`` instructions, ``n_navigation`` target samples."""
    out: dict[str, Any] = {}
    out.update(subgoal_metrics(predictor, subgoal_rows))
    out.update(target_metrics(predictor, target_rows))
    out['n'] = len(subgoal_rows)
    out['n_navigation'] = len(target_rows)
    return out


def by_next_type(predictor: Predictor, rows: Sequence[TargetExample]
                 ) -> dict[str, dict[str, float]]:
    """Target metrics split by the type of the subgoal after the navigation."""
    kinds = sorted({r.next_subgoal_type for r in rows})
    out = {}
    for kind in kinds:
        part = [r for r in rows if r.next_subgoal_type == kind]
        out[kind] = {**target_metrics(predictor, part), 'n': len(part)}
    return out


ORACLE_SCENE_NOTE = (
    "ORACLE: the first of the target parser's ranked readings whose target and container types "
    'the floor plan has (layouts/<plan>-objects.json), else its first: what choosing among the '
    'readings by which types are present can reach with a perfect map')


def ranked_metrics(parser: LoadedParser, rows: Sequence[TargetExample],
                   scene_types: Callable[[TargetExample], frozenset[str]] | None = None
                   ) -> dict[str, Any]:
    """How often the right (target, container) is among the target parser's ranked readings
    (top 3, top 5), and, with ``scene_types`` (ORACLE: the object types of an example's floor
    plan), how often the first reading whose types are all in the scene is right."""
    ranked = parser.candidates([r.text for r in rows], [r.next_text for r in rows])
    gold = [(r.target, r.container) for r in rows]
    pairs = [[(c.target, c.container) for c in cands] for cands in ranked]
    out: dict[str, Any] = {
        f'target_and_container_top{k}_accuracy': _mean([g in p[:k] for g, p in
                                                        zip(gold, pairs, strict=True)])
        for k in (3, 5)}
    if scene_types is not None:
        chosen = []
        for row, readings in zip(rows, pairs, strict=True):
            types = scene_types(row)
            present = [p for p in readings
                       if p[0] in types and (p[1] == NO_CONTAINER or p[1] in types)]
            chosen.append((present or readings)[0])
        out['oracle_scene_target_and_container_accuracy'] = _mean(
            [c == g for c, g in zip(chosen, gold, strict=True)])
        out['oracle_scene_note'] = ORACLE_SCENE_NOTE
    return out


# The brief's targets for the parsers; `parsers eval` reports each against its measurement.
TARGETS = {'subgoal_nav_accuracy': 0.98, 'target_and_container_accuracy': 0.93}


def against_targets(measured: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """``{metric: {measured, target, met}}`` for the metrics that have a target."""
    return {key: {'measured': measured[key], 'target': target,
                  'met': bool(measured[key] >= target)}
            for key, target in TARGETS.items() if key in measured}
