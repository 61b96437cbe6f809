"""Training the task reader on alfred_train, choosing on held-out train floor plans.

Data: ``alfred_train`` split by floor plan into ``fit`` (everything but :data:`TUNE_FLOOR_PLANS`)
and ``tune`` (those 11 plans: 2 kitchens and 3 each of the other room types, which have fewer
tasks per plan). alfred_dev_unseen is never read here.

1. The template bank: the template of every ``fit`` plan (:func:`.templates.template_of`, checked
   against the target parser's labels), counted.
2. The goal-text model (:mod:`.goal_model`) on every ``fit`` annotation's goal text; Adam, lr
   1e-3 constant then linear to 0, summed cross-entropy over the heads; the epoch with the best
   mean log-likelihood on ``tune`` is kept.
3. The weights of the joint score (:class:`.search.Weights`), by coordinate ascent over a grid
   maximising per-task accuracy on ``tune``: readings are pooled per task from searches under a
   few weight settings, and each candidate weight vector re-ranks the pools.

The per-instruction parsers are the shipped ones; they were trained on all of alfred_train, the
``tune`` plans included, so on ``tune`` their readings are more often right than on unseen
floor plans (docs/task_reader.md).
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import torch
from torch import nn

from amslam_common.progress import Progress

from ..parsers.labels import DEFAULT_RULES, NAVIGATION, navigation_target, subgoals
from ..parsers.tokenizer import Vocabulary
from ..parsers.training import lr_factor
from .evaluation import GoldTask, judge
from .goal_model import HEADS, GoalConfig, GoalModel, GoalNet, encode_goals, goal_labels
from .reader import TaskReader
from .search import FEATURES, GoalLogp, Reading, TaskSearch, Weights
from .templates import Template, TemplateBank, TemplateError, navigation_pairs, template_of

TUNE_FLOOR_PLANS: tuple[str, ...] = (
    'FloorPlan2', 'FloorPlan15', 'FloorPlan205', 'FloorPlan218', 'FloorPlan224', 'FloorPlan303',
    'FloorPlan316', 'FloorPlan327', 'FloorPlan403', 'FloorPlan417', 'FloorPlan427',
)
GRID: dict[str, tuple[float, ...]] = {
    'prior': (0.0, 0.25, 0.5, 1.0, 2.0, 3.0),
    'task': (0.0, 0.25, 0.5, 1.0, 2.0, 3.0),
    'steps': (0.0, 0.25, 0.5, 1.0, 2.0, 3.0),
    'goal': (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0),
    'violations': (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0),
}
POOL_WEIGHTS: tuple[Weights, ...] = (
    Weights(), Weights(goal=0.0), Weights(goal=2.5), Weights(violations=0.0),
    Weights(prior=0.0, task=0.0),
)
Trajectory = Mapping[str, Any]


def split_fit_tune(trajs: Sequence[Trajectory]) -> tuple[list[Trajectory], list[Trajectory]]:
    """(fit, tune): trajectories outside / inside :data:`TUNE_FLOOR_PLANS`."""
    tune = set(TUNE_FLOOR_PLANS)
    fit = [t for t in trajs if t['scene']['floor_plan'] not in tune]
    held = [t for t in trajs if t['scene']['floor_plan'] in tune]
    return fit, held


def plan_labels(traj: Trajectory, directory: str | None = None) -> dict[int, tuple[str, str]]:
    """The target parser's labels of a trajectory's navigations (the shipped rules)."""
    from ..parsers.alfred_spatial import locator

    plan = subgoals(traj)
    where = locator(traj, directory)
    return {i: navigation_target(plan, i, DEFAULT_RULES, where) for i, s in enumerate(plan[:-1])
            if s['discrete_action']['action'] == NAVIGATION}


def build_bank(trajs: Sequence[Trajectory], directory: str | None = None
               ) -> tuple[TemplateBank, dict[str, int]]:
    """The bank of the trajectories' templates, and how many plans it could not express."""
    templates: list[Template] = []
    skipped = 0
    for traj in trajs:
        try:
            templates.append(template_of(traj, plan_labels(traj, directory))[0])
        except TemplateError:
            skipped += 1
    return TemplateBank.build(templates), {'plans': len(trajs), 'not_expressed': skipped}


def goal_examples(trajs: Sequence[Trajectory]) -> list[tuple[str, dict[str, str]]]:
    """(goal text, head labels) of every annotation with a goal text."""
    out = []
    for traj in trajs:
        labels = goal_labels(traj)
        for ann in traj['turk_annotations']['anns']:
            goal = str(ann.get('task_desc', '')).strip()
            if goal:
                out.append((goal, labels))
    return out


@dataclass
class GoalTrainSettings:
    """Optimisation of the goal model."""

    epochs: int = 8
    batch_size: int = 64
    lr: float = 1e-3
    seed: int = 0
    threads: int = 1
    model: dict[str, Any] = field(default_factory=dict)  # GoalConfig overrides

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _targets(model: GoalModel, examples: Sequence[tuple[str, dict[str, str]]]) -> torch.Tensor:
    """[N, H] class ids of the examples' labels (an unknown class is a ValueError)."""
    rows = []
    for _, labels in examples:
        try:
            rows.append([model.index[h][labels[h]] for h in HEADS])
        except KeyError as err:
            raise ValueError(f'goal label {err} is not a class of the goal model') from err
    return torch.tensor(rows, dtype=torch.long)


def _argmax(scores: dict[str, float]) -> str:
    """The key of the highest score."""
    return max(scores.items(), key=lambda kv: kv[1])[0]


def goal_log_likelihood(model: GoalModel, examples: Sequence[tuple[str, dict[str, str]]]
                        ) -> dict[str, float]:
    """Mean log-likelihood per head and accuracy per head on labelled goal texts."""
    logps = model.log_probs([g for g, _ in examples])
    out: dict[str, float] = {}
    for h in HEADS:
        ll = [lp[h][labels[h]] for lp, (_, labels) in zip(logps, examples, strict=True)]
        acc = [_argmax(lp[h]) == labels[h]
               for lp, (_, labels) in zip(logps, examples, strict=True)]
        out[f'{h}_log_likelihood'] = round(sum(ll) / len(ll), 4)
        out[f'{h}_accuracy'] = round(sum(acc) / len(acc), 4)
    out['mean_log_likelihood'] = round(sum(out[f'{h}_log_likelihood'] for h in HEADS)
                                       / len(HEADS), 4)
    return out


def fit_goal_model(train: Sequence[tuple[str, dict[str, str]]],
                   tune: Sequence[tuple[str, dict[str, str]]], vocab: Vocabulary,
                   classes: Mapping[str, list[str]], settings: GoalTrainSettings
                   ) -> tuple[GoalModel, dict[str, Any]]:
    """Train a GoalNet; the epoch with the best mean log-likelihood on ``tune`` is kept."""
    torch.manual_seed(settings.seed)
    rng = random.Random(settings.seed)
    torch.set_num_threads(settings.threads)
    config = GoalConfig(vocab_size=len(vocab), head_sizes=[len(classes[h]) for h in HEADS],
                        **settings.model)
    model = GoalModel(GoalNet(config), vocab, classes)
    y = _targets(model, train)
    ids = encode_goals(vocab, [g for g, _ in train], config.max_len)
    optimiser = torch.optim.Adam(model.net.parameters(), lr=settings.lr)
    per_epoch = math.ceil(len(train) / settings.batch_size)
    total = per_epoch * settings.epochs
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimiser, lambda s: lr_factor(s, total))
    loss_fn = nn.CrossEntropyLoss()
    best, best_state = -math.inf, None
    history: list[dict[str, Any]] = []
    start, cpu = time.monotonic(), time.process_time()
    for epoch in range(settings.epochs):
        model.net.train()
        order = list(range(len(train)))
        rng.shuffle(order)
        bar = Progress(per_epoch, f'goal model epoch {epoch + 1}/{settings.epochs}')
        for k in range(0, len(order), settings.batch_size):
            batch = order[k:k + settings.batch_size]
            x = ids[batch]
            x = x[:, :int((x != 0).sum(1).max())]
            logits = model.net(x)
            loss = sum(loss_fn(lg, y[batch, h]) for h, lg in enumerate(logits))
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            scheduler.step()
            bar.update(1, f'loss {loss.item():.3f}')
        metrics = goal_log_likelihood(model, tune)
        history.append({'epoch': epoch + 1, 'tune': metrics,
                        'elapsed_s': round(time.monotonic() - start, 1)})
        improved = metrics['mean_log_likelihood'] > best
        if improved:
            best = metrics['mean_log_likelihood']
            best_state = {k: v.detach().clone() for k, v in model.net.state_dict().items()}
        bar.close(f'goal model epoch {epoch + 1}: tune mean log-likelihood '
                  f"{metrics['mean_log_likelihood']}{' (best)' if improved else ''}")
    assert best_state is not None
    model.net.load_state_dict(best_state)
    model.net.eval()
    info = {'train_seconds': round(time.monotonic() - start, 1),
            'train_cpu_seconds': round(time.process_time() - cpu, 1),
            'best_epoch': max(history, key=lambda r: r['tune']['mean_log_likelihood'])['epoch'],
            'history': history, 'n_train_examples': len(train),
            'parameters': sum(p.numel() for p in model.net.parameters()),
            'settings': settings.to_dict()}
    return model, info


# ------------------------------------------------------------------ the weights


@dataclass
class Pool:
    """The candidate readings of one task with whether each is right."""

    features: list[tuple[float, ...]]
    right: list[bool]


def _key(r: Reading) -> tuple[Any, ...]:
    a = r.assignment
    return (r.template, tuple(sorted(a.roles.items())), tuple(sorted(a.others.items())),
            tuple(sorted(a.locs.items())))


def build_pools(reader: TaskReader, tasks: Sequence[GoldTask],
                evidence: Sequence[Any], goals: Sequence[GoalLogp],
                settings: Sequence[Weights] = POOL_WEIGHTS) -> list[Pool]:
    """Per task, the readings the searches under ``settings`` keep, judged."""
    pools = []
    bar = Progress(len(tasks), 'reading pools')
    for task, ev, goal in zip(tasks, evidence, goals, strict=True):
        found: dict[tuple[Any, ...], Reading] = {}
        for weights in settings:
            search = TaskSearch(ev, goal, reader.bank, reader.constraints, weights,
                                reader.settings)
            for r in search.readings():
                found.setdefault(_key(r), r)
        pool = Pool([], [])
        for r in found.values():
            pool.features.append(r.features)
            pool.right.append(judge(task, r.template.actions,
                                    navigation_pairs(r.template, r.assignment)).right)
        pools.append(pool)
        bar.update(1)
    bar.close()
    return pools


def pool_accuracy(pools: Sequence[Pool], weights: Weights) -> float:
    """Share of tasks whose best-scored pooled reading is right (no reading: wrong)."""
    right = 0
    for pool in pools:
        if pool.features:
            scores = [weights.score(f) for f in pool.features]
            right += pool.right[max(range(len(scores)), key=scores.__getitem__)]
    return right / max(1, len(pools))


def tune_weights(pools: Sequence[Pool], start: Weights | None = None, rounds: int = 3,
                 grid: Mapping[str, Sequence[float]] = GRID,
                 log: Callable[[str], None] | None = None) -> tuple[Weights, list[dict[str, Any]]]:
    """Coordinate ascent over ``grid`` (``targets`` stays 1: the scale of the score does not
    change its order); ties keep the current value."""
    weights = start or Weights()
    best = pool_accuracy(pools, weights)
    history = [{'round': 0, 'weights': weights.to_dict(), 'tune_task_accuracy': round(best, 4)}]
    for rnd in range(1, rounds + 1):
        changed = False
        for name in FEATURES:
            if name not in grid:
                continue
            for value in grid[name]:
                trial = replace(weights, **{name: value})
                acc = pool_accuracy(pools, trial)
                if acc > best + 1e-12:
                    weights, best, changed = trial, acc, True
        history.append({'round': rnd, 'weights': weights.to_dict(),
                        'tune_task_accuracy': round(best, 4)})
        if log is not None:
            log(f'weights round {rnd}: {weights.to_dict()} -> {best:.4f}')
        if not changed:
            break
    return weights, history


def choose_scene_floor(tasks: Sequence[GoldTask], evidence: Sequence[Sequence[Any]],
                       max_count: int = 8, coverage: float = 0.9) -> dict[str, Any]:
    """The floor of the scene alternatives (:class:`~.reader.SceneAlternatives`), chosen on
    the tune floor plans.

    For every navigation whose labelled target is not the target parser's most probable one,
    the label's probability where it ranks among the parser's next ``max_count`` targets; the
    floor is the ``1 - coverage`` quantile of those probabilities (``coverage`` of the labels
    within reach of the list stay above it). Also reports how many navigations that is, and how
    long the lists get at that floor (what the execution phase checks against its view).
    """
    if not 0.0 < coverage < 1.0 or max_count < 1:
        raise ValueError('need 0 < coverage < 1 and max_count >= 1')
    navigations = wrong = 0
    in_reach: list[float] = []
    beyond = 0
    probs_of_lists: list[list[float]] = []
    for task, ev in zip(tasks, evidence, strict=True):
        for i, (target, _) in task.pairs.items():
            if i >= len(ev):
                continue
            navigations += 1
            ranked = ev[i].best_targets(max_count + 1)
            probs_of_lists.append([math.exp(lp) for _, lp in ranked[1:]])
            if ranked[0][0] == target:
                continue
            wrong += 1
            found = [math.exp(lp) for t, lp in ranked[1:] if t == target]
            if found:
                in_reach.append(found[0])
            else:
                beyond += 1
    if not in_reach:
        raise ValueError('no navigation of the tune tasks has its label among the next targets')
    in_reach.sort()
    floor = in_reach[math.floor((1.0 - coverage) * len(in_reach))]
    lengths = [sum(p >= floor for p in probs) for probs in probs_of_lists]
    return {
        'floor': floor, 'max_count': max_count, 'coverage': coverage,
        'chosen_on': 'alfred_train tune floor plans (TUNE_FLOOR_PLANS)',
        'navigations': navigations, 'parser_top_target_wrong': wrong,
        'label_among_next_targets': len(in_reach), 'label_beyond_the_list': beyond,
        'labels_kept_at_floor': sum(p >= floor for p in in_reach),
        'mean_list_length_at_floor': round(sum(lengths) / max(len(lengths), 1), 3),
    }
