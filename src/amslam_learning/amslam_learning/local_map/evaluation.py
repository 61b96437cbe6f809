"""The figures of the local-map CNN: patch metrics, and aggregated maps after explorations.

**Patch metrics** (:func:`patch_metrics`): the split's pose groups (the perception dataset, 128 px
frames resized like the training data) through the network; per-channel IoU and navigable
accuracy (:mod:`amslam_mapping.neural_predictor.metrics`) on all 70 cells and on the cells some
pixel sees.

**Aggregated maps** (:func:`map_metrics`): a task of the split is reset in the simulator (in
process, 300 x 300 camera, the default varied appearance), the random exploration policy runs
through :class:`amslam_exploration.phase.ExplorationPhase` with the paper's augmentation (spins
and the zigzag), and every frame feeds one :class:`~amslam_mapping.pipeline.MappingPipeline` per
predictor, exactly as mapping_node feeds its own (map poses from the world poses, the explored
area marked at policy steps). The policy is driven by the map of the first pipeline (``driver``):
with ``driver='oracle'`` all predictors map the *same* frames, the fair comparison; with
``driver='neural'`` the learned map steers its own exploration (closed loop). After the
exploration each 37 x 37 map (confidence > 0.5; the navigable channel also post-processed as
the planner sees it) is compared with :func:`amslam_sim.render.gt_semantic_map.semantic_map` on
all cells and on the cells some placed patch covered. The ORACLE predictor (ground-truth depth
and ids) is the upper bound of what a 10 x 7 patch per pose can give.

This module is an evaluation tool: it imports the simulator and the exploration package (which
itself depends on amslam_mapping), unlike the predictor the node loads; hence it lives in
amslam_learning, not amslam_mapping (``python -m amslam_learning.local_map eval|sample``).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from amslam_common.map_frame import MapPose, WorldPose, world_to_map
from amslam_common.progress import NullStream, Progress
from amslam_common.vocabulary import MAP_CHANNELS, NAVIGABLE_CHANNEL
from amslam_mapping.local_predictor import LOCAL_ANCHOR, LocalPredictor, OracleLocalPredictor
from amslam_mapping.neural_predictor import checkpoint
from amslam_mapping.neural_predictor.data import load_groups, shard_paths
from amslam_mapping.neural_predictor.metrics import THRESHOLD, IouCounts, PatchMetrics
from amslam_mapping.neural_predictor.predictor import NeuralLocalPredictor
from amslam_mapping.neural_predictor.training import predict_groups
from amslam_mapping.neural_slam import SemanticMap
from amslam_mapping.observations import CameraFrame
from amslam_mapping.pipeline import MappingPipeline


def patch_metrics(model: Any, split_dir: Path, cache: Path | None,
                  shards: int | None = None, quiet: bool = True) -> dict[str, Any]:
    """Patch metrics of ``model`` on every pose group of a rendered split."""
    paths = shard_paths(split_dir, shards)
    if not paths:
        raise FileNotFoundError(f'no finished shards in {split_dir}')
    cfg = model.config
    groups = load_groups(paths, cache, cfg.image_size, cfg.horizons)
    metrics = PatchMetrics()
    device = next(model.parameters()).device
    bar = Progress(len(groups), 'patch metrics', stream=NullStream() if quiet else None)
    for start in range(0, len(groups), 512):
        rows = np.arange(start, min(start + 512, len(groups)))
        metrics.add(predict_groups(model, groups, rows, device), groups.patch[rows],
                    groups.seen[rows])
        bar.update(len(rows))
    bar.close()
    out = metrics.summary()
    prior = PatchMetrics()  # the best constant patch: each cell's majority over this very set
    constant = (groups.patch.mean(axis=0, dtype=np.float64) > 0.5).astype(np.float32)
    prior.add(np.broadcast_to(constant, groups.patch.shape), groups.patch, groups.seen)
    summary = prior.summary()
    out['constant_baseline'] = {c: {k: summary[c][k] for k in (
        'mean_iou_large', 'navigable_iou', 'navigable_accuracy')} for c in ('all_cells',
                                                                           'seen_cells')}
    out['split'] = split_dir.name
    out['shards'] = len(paths)
    out['floor_plans'] = sorted(groups.floor_plans)
    return out


# -- the fixed development sample ------------------------------------------------------------------
FIXED_SAMPLE_SPLIT = 'alfred_dev_unseen'
FIXED_SAMPLE_TRAJECTORIES = (0, 60, 120, 180)
FIXED_SAMPLE_POSES = 6
"""The fixed sample the shipped checkpoint's sidecar cites and its test checks: these
alfred_dev_unseen trajectories (in the replica's order), at their start pose and
``FIXED_SAMPLE_POSES`` sampled poses each (seeded), rendered at the camera's 300 x 300."""


@dataclass
class FixedSample:
    """Pose groups at 300 x 300: ``frames`` (3 rgb-only CameraFrames each), ``patch uint8
    [G, 21, 10, 7]``, ``seen bool [G, 10, 7]``, and the floor plans."""

    frames: list[list[CameraFrame]]
    patch: np.ndarray
    seen: np.ndarray
    floor_plans: list[str]


def fixed_sample(directory: str | None = None) -> FixedSample:
    """Render :data:`FIXED_SAMPLE_TRAJECTORIES` (module constants) with the dataset recorder."""
    from amslam_sim.alfred import replica
    from amslam_sim.simulator import SimConfig, Simulator
    from amslam_sim.tools.dataset_recorder import record

    provider = replica.provider(directory)
    refs = provider.trajectory_refs(FIXED_SAMPLE_SPLIT)
    sim = Simulator(SimConfig(max_steps=10**6, max_failures=10**6))
    frames: list[list[CameraFrame]] = []
    patches, seen, plans = [], [], []
    for k in FIXED_SAMPLE_TRAJECTORIES:
        traj = provider.store.trajectory(refs[k])
        spec = provider.trajectory_episode(traj, FIXED_SAMPLE_SPLIT, k, seed=0)
        sim.reset_scene(spec.scene, FIXED_SAMPLE_SPLIT, k, 0, copy=False)
        rec = record(sim, [], FIXED_SAMPLE_POSES, (FIXED_SAMPLE_SPLIT, k, 0))
        groups: list[list[CameraFrame]] = [[] for _ in rec.pose]
        for rgb, g, h in zip(rec.rgb, rec.frame_group, rec.frame_horizon, strict=True):
            groups[g].append(CameraFrame(int(h), rgb))
        frames += groups
        patches += rec.patch
        seen += rec.seen
        plans += [traj['scene']['floor_plan']] * len(groups)
    return FixedSample(frames, np.stack(patches).astype(np.uint8), np.stack(seen), plans)


def fixed_sample_metrics(predictor: NeuralLocalPredictor, sample: FixedSample
                         ) -> dict[str, Any]:
    """Patch metrics of the predictor's own ``predict`` path (300 px frames resized inside)."""
    metrics = PatchMetrics()
    for start in range(0, len(sample.frames), 32):
        chunk = sample.frames[start:start + 32]
        metrics.add(predictor.predict_many(chunk), sample.patch[start:start + 32],
                    sample.seen[start:start + 32])
    out = metrics.summary()
    out['trajectories'] = list(FIXED_SAMPLE_TRAJECTORIES)
    out['floor_plans'] = sorted(set(sample.floor_plans))
    return out


# -- explorations ---------------------------------------------------------------------------------
@dataclass
class ExploredMaps:
    """One exploration: per predictor its confidences ``float32 [21, 37, 37]`` and
    post-processed navigable ``bool [37, 37]``; the ground truth ``bool [21, 37, 37]``; the
    cells some placed patch covered ``bool [37, 37]``; the exploration's figures."""

    confidences: dict[str, np.ndarray]
    navigable: dict[str, np.ndarray]
    truth: np.ndarray
    covered: np.ndarray
    facts: dict[str, Any]


def _world_pose(state: Any) -> WorldPose:
    return WorldPose(float(state.x), float(state.y), int(state.rotation_deg))


def explore(split: str, index: int, predictors: Mapping[str, LocalPredictor], driver: str,
            max_steps: int = 500, seed: int = 0) -> ExploredMaps:
    """Reset (split, index, seed), explore with the random policy driven by ``driver``'s map,
    and return every predictor's aggregated map (module docstring)."""
    from amslam_exploration.budget import ExplorationBudget
    from amslam_exploration.driver import ExplorationDriver
    from amslam_exploration.phase import AgentView, ExplorationPhase, ExplorationWorld, StepMaps
    from amslam_exploration.policy import ExplorationTask
    from amslam_exploration.random_exploration import RandomExplorationPolicy
    from amslam_sim.render.gt_semantic_map import semantic_map
    from amslam_sim.session import EpisodeSession
    from amslam_sim.world.scene import Pose

    session = EpisodeSession()
    task = session.reset(split, index, seed)
    sim = session.sim
    table = {k: (v.object_id, v.object_type) for k, v in sim.instance_table().items()}
    for p in predictors.values():
        p.set_id_table(table)
    start_state = sim.state
    start = _world_pose(start_state)
    truth = semantic_map(sim.scene, Pose(*start_state.cell, start_state.rotation_deg))
    pipelines = {name: MappingPipeline(p, None, start) for name, p in predictors.items()}
    poses: set[MapPose] = set()

    class SimWorld(ExplorationWorld):
        """The simulator in process; every frame feeds every pipeline."""

        def _feed(self, mark: bool) -> AgentView:
            state = sim.state
            obs = sim.observe()
            pose = world_to_map(_world_pose(state), start)
            poses.add(pose)
            full = CameraFrame(state.horizon_deg, obs.rgb, obs.depth, obs.instance_ids)
            rgb_only = CameraFrame(state.horizon_deg, obs.rgb)
            for name, pipe in pipelines.items():
                pipe.observe(full if predictors[name].needs_ground_truth else rgb_only, pose)
                if mark:
                    pipe.mark_explored(pose)
            return AgentView(pose, state.horizon_deg, state.step_count, state.done,
                             self.last[0], self.last[1])

        last: tuple[str, bool] = ('', True)

        def start(self) -> AgentView:
            return self._feed(True)

        def maps(self, agent: AgentView) -> StepMaps:
            pipe = pipelines[driver]
            return StepMaps(pipe.current_map().navigable(), pipe.explored.egocentric(agent.pose))

        def execute(self, action: str, injected: bool) -> AgentView:
            result = session.step(action, None)
            self.last = (action, result.success)
            return self._feed(not injected)

        def announce_stop(self) -> None:
            pass

    began = time.monotonic()
    explorer = ExplorationDriver(RandomExplorationPolicy(seed),
                                 budget=ExplorationBudget(max_steps, 4))
    result = ExplorationPhase(explorer, SimWorld()).run(ExplorationTask(goal=task.goal_text))
    covered = SemanticMap()
    ones = np.zeros((len(MAP_CHANNELS), 10, 7), dtype=np.float32)
    ones[NAVIGABLE_CHANNEL] = 1.0
    for pose in poses:
        covered.update(pose, ones)
    confidences, navigable = {}, {}
    for name, pipe in pipelines.items():
        pipe.flush()
        confidences[name] = np.array(pipe.semantic_map.confidences, dtype=np.float32)
        navigable[name] = pipe.semantic_map.navigable()
    facts = {'split': split, 'index': index, 'seed': seed, 'driver': driver,
             'task_id': task.task_id, 'scene': task.scene_id,
             'steps': result.steps, 'policy_steps': result.policy_steps,
             'coverage': result.coverage, 'stop_reason': result.stop_reason,
             'seconds': round(time.monotonic() - began, 1)}
    return ExploredMaps(confidences, navigable, truth,
                        covered.confidences[NAVIGABLE_CHANNEL] > 0, facts)


class MapMetrics:
    """Aggregated-map IoU per predictor, pooled over explorations (all cells, covered cells,
    and the post-processed navigable channel)."""

    def __init__(self) -> None:
        self.counts: dict[str, dict[str, IouCounts]] = {}

    def add(self, maps: ExploredMaps) -> None:
        truth = maps.truth[None]
        for name, conf in maps.confidences.items():
            pred = conf[None] > THRESHOLD
            post = pred.copy()
            post[0, NAVIGABLE_CHANNEL] = maps.navigable[name]
            c = self.counts.setdefault(name, {k: IouCounts() for k in
                                              ('all_cells', 'covered_cells', 'postprocessed')})
            c['all_cells'].add(pred, truth, np.ones((1, *maps.covered.shape), dtype=bool))
            c['covered_cells'].add(pred, truth, maps.covered[None])
            c['postprocessed'].add(post, truth, np.ones((1, *maps.covered.shape), dtype=bool))

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name, counts in self.counts.items():
            post = counts['postprocessed'].summary()
            out[name] = {'all_cells': counts['all_cells'].summary(),
                         'covered_cells': counts['covered_cells'].summary(),
                         'navigable_postprocessed': {
                             'iou': post['navigable_iou'],
                             'accuracy': post['navigable_accuracy']}}
        return out


def map_metrics(model: Any, split: str, indices: list[int], max_steps: int,
                drivers: tuple[str, ...] = ('oracle', 'neural'), quiet: bool = True
                ) -> dict[str, Any]:
    """Explorations of ``indices`` of ``split``; map metrics per driver and predictor."""
    neural = NeuralLocalPredictor(model, threads=None)
    oracle = OracleLocalPredictor({}, fill_blind_rows=1)
    out: dict[str, Any] = {}
    for driver in drivers:
        metrics = MapMetrics()
        runs = []
        bar = Progress(len(indices), f'explorations ({driver} map drives)',
                       stream=NullStream() if quiet else None)
        for index in indices:
            maps = explore(split, index, {driver: neural if driver == 'neural' else oracle,
                                          **({'oracle': oracle} if driver != 'oracle'
                                             else {'neural': neural})},
                           driver, max_steps)
            metrics.add(maps)
            runs.append(maps.facts)
            bar.update(1)
        bar.close()
        out[f'{driver}_drives'] = {'explorations': runs, 'maps': metrics.summary()}
    return out


def evaluate_command(args: argparse.Namespace) -> dict[str, Any]:
    """What ``python -m amslam_learning.local_map eval`` prints (see :mod:`.cli`)."""
    device = torch.device(args.device)
    model = checkpoint.load(args.checkpoint or None, device)
    out: dict[str, Any] = {'checkpoint': str(checkpoint.resolve(args.checkpoint or None)),
                           'split': args.split, 'threshold': THRESHOLD,
                           'anchor': list(LOCAL_ANCHOR)}
    began = time.monotonic()
    if not args.no_patch:
        cache = None if args.no_cache else args.cache / args.split
        out['patch'] = patch_metrics(model, args.data / args.split, cache, args.shards,
                                     args.quiet)
    if not args.no_map:
        indices = [i * args.stride for i in range(args.tasks)]
        drivers = tuple(d for d in args.drivers.split(',') if d)
        out['map'] = {'tasks': indices, 'max_steps': args.max_steps,
                      **map_metrics(model.cpu(), args.split, indices, args.max_steps,
                                    drivers, quiet=args.quiet)}
    if args.fixed_sample:
        out['fixed_sample'] = fixed_sample_metrics(NeuralLocalPredictor(model.cpu(),
                                                                        threads=None),
                                                   fixed_sample())
    out['seconds'] = round(time.monotonic() - began, 1)
    return out
