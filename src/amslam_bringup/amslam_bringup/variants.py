"""The agent variants of the paper's tables, each one name, as node parameters.

Every result records the variant, the parameters it set and which parts were oracle (ground
truth from the simulator) so that no number is mistaken for a learned agent's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from amslam_bringup.graph import Overrides
from amslam_mapping.neural_slam import MapAgreement


@dataclass(frozen=True)
class Variant:
    """One agent variant: node parameters, and what each part of the agent is.

    ``purpose`` says what the variant is for; ``description`` adds the parts that are ORACLE
    (read the simulator's ground truth), so that no figure is mistaken for a learned agent's.
    """

    name: str
    purpose: str
    overrides: Overrides
    parts: dict[str, str] = field(default_factory=dict)

    @property
    def oracle_parts(self) -> list[str]:
        return [part for part, what in self.parts.items() if what.lower().startswith('oracle')]

    @property
    def description(self) -> str:
        oracle = self.oracle_parts
        return (f"{self.purpose}; ORACLE: {', '.join(oracle)}" if oracle
                else f'{self.purpose}; no oracle part')


# Oracle perception reads the simulator's ground-truth depth and instance ids.
_ORACLE_PERCEPTION: dict[str, dict[str, Any]] = {
    'mapping_node': {'local_predictor': 'oracle', 'detector': 'oracle'},
    'sim_node': {'publish_ground_truth': True}}
_ORACLE_EXPLORE_PARTS = {
    'perception': 'oracle (ground-truth depth and instance ids)',
    'exploration': 'random (paper appendix, Ablation I)',
    'navigation': 'planner (waypoints + Dijkstra + horizon search)',
    'interaction': 'oracle (ground-truth masks of the target type)',
}


def _merge(*layers: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    merged: dict[str, dict[str, Any]] = {}
    for layer in layers:
        for node, params in layer.items():
            merged.setdefault(node, {}).update(params)
    return merged


def _gt_nav(name: str, description: str, **execution: object) -> Variant:
    overrides = _merge(_ORACLE_PERCEPTION,
                       {'exploration_node': {'policy': 'none'},
                        'execution_node': {'navigation': 'expert', **execution}})
    parts = {'perception': 'oracle', 'exploration': 'none',
             'navigation': 'oracle (expert actions)',
             'interaction': 'oracle (ground-truth masks of the target type)'}
    return Variant(name, description, overrides, parts)


_TRANSFORMER = ('transformer (the learned object interaction transformer: the instruction, the '
                'frames and the past actions -> the next action and its object type)')


def _gt_nav_transformer(name: str, description: str, oracle_masks: bool = False,
                        **execution: object) -> Variant:
    """Expert navigation, then the object interaction transformer one action at a time (no
    expert re-navigation after a failed subgoal), masks from the learned segmenter or ORACLE."""
    base = _gt_nav(name, description, interaction_policy='transformer',
                   mask_source='oracle' if oracle_masks else 'learned',
                   expert_renavigation=False, **execution)
    parts = {**base.parts, 'interaction': _TRANSFORMER,
             'masks': ('oracle (ground-truth masks of the predicted type)' if oracle_masks
                       else "learned (the segmenter's most confident instance of the predicted "
                       'type)')}
    return Variant(name, description, base.overrides, parts)


def _oracle_explore(name: str, description: str, planner: dict[str, object] | None = None,
                    execution: dict[str, object] | None = None) -> Variant:
    overrides = _merge(_ORACLE_PERCEPTION,
                       {'exploration_node': {'policy': 'random'},
                        'planner_node': planner or {}, 'execution_node': execution or {}})
    return Variant(name, description, overrides, dict(_ORACLE_EXPLORE_PARTS))


def _learned_explore(name: str, description: str, exploration: str,
                     **params: object) -> Variant:
    """Oracle perception and interaction, the planner, and a learned or search exploration
    policy (its navigation subgoals read by the learned parsers, never the oracle's)."""
    overrides = _merge(_ORACLE_PERCEPTION, {'exploration_node': params})
    return Variant(name, description, overrides,
                   {**_ORACLE_EXPLORE_PARTS, 'exploration': exploration})


_MULTIMODAL = ('multimodal transformer (learned; navigation subgoals read by the learned '
               'parsers)')
_LEARNED_EXPLORE = (
    _learned_explore('multimodal-explore', 'Table 3: the multimodal exploration module',
                     _MULTIMODAL, policy='multimodal'),
    _learned_explore('multimodal-explore-no-lang', 'Table 3: - lang. (no language)',
                     _MULTIMODAL + ', no language', policy='multimodal',
                     multimodal_language='none'),
    _learned_explore('multimodal-explore-no-lang-partial',
                     "Table 3: - lang. (partial): only the navigation subgoal's instruction",
                     _MULTIMODAL + ', no next instruction', policy='multimodal',
                     multimodal_language='partial'),
    _learned_explore('multimodal-explore-no-explored-area', 'Table 3: - explored area',
                     _MULTIMODAL + ', no explored area', policy='multimodal',
                     multimodal_explored_area=False),
    _learned_explore('semantic-search-explore',
                     'beyond the paper: search where the target is likely (location prior '
                     'counted from ALFRED train scenes)',
                     'semantic search (learned location prior; navigation subgoals and targets '
                     'read by the learned parsers)', policy='semantic-search'),
    _learned_explore('multimodal-search-explore',
                     'beyond the paper: the multimodal module, with the semantic search deciding '
                     'when a subgoal is done and taking over after an early Stop',
                     _MULTIMODAL + ' + semantic search', policy='multimodal-search'),
)

LEARNED_SIGHTING_QUERY = 0.25
"""learned-perception's ``mapping_node.detector_sighting_query`` (docs/segmenter.md)."""
LEARNED_MAP_AGREEMENT = MapAgreement(navigable=0.5, objects=0.2)
"""learned-perception's agreement rule for the learned patches (docs/neural_slam.md)."""

# Learned perception: the segmenter (detector, interaction masks) and the Neural SLAM local-map
# CNN from RGB alone; the simulator publishes no ground truth and no oracle service is called.
_LEARNED_PERCEPTION = Variant(
    'learned-perception',
    'learned perception (segmenter + Neural SLAM local-map CNN), random exploration, the '
    'planner, the rule interaction decomposition with learned masks; run it with --subgoals '
    'parser or task for an agent without ground truth',
    _merge({'sim_node': {'publish_ground_truth': False},
            'mapping_node': {'local_predictor': 'neural', 'detector': 'learned',
                             # type-query sightings for the small-object store and the
                             # agreement rule of the map (chosen on the held-out train floor
                             # plans, docs/neural_slam.md)
                             'detector_sighting_query': LEARNED_SIGHTING_QUERY,
                             'map_agreement_navigable': LEARNED_MAP_AGREEMENT.navigable,
                             'map_agreement_objects': LEARNED_MAP_AGREEMENT.objects},
            'exploration_node': {'policy': 'random'},
            'execution_node': {'mask_source': 'learned'}}),
    {'perception': 'learned (segmenter with type-query sightings + Neural SLAM local-map CNN '
                   'with the agreement rule, RGB only)',
     'exploration': 'random (paper appendix, Ablation I)',
     'navigation': 'planner (waypoints + Dijkstra + horizon search) on the learned map',
     'interaction': "rules (ALFRED's per-type decomposition, reads no ground truth with learned "
                    "subgoals) with the learned segmenter's masks"})

# Issue #13's learned-perception row: the same learned perception, the multimodal module
# exploring (its navigation subgoals read by the learned parsers).
_LEARNED_PERCEPTION_MULTIMODAL = Variant(
    'learned-perception-multimodal-explore',
    'learned perception (as learned-perception) with the multimodal exploration module instead '
    'of random exploration; run it with --subgoals parser or task for an agent without ground '
    'truth',
    _merge(_LEARNED_PERCEPTION.overrides, {'exploration_node': {'policy': 'multimodal'}}),
    {**_LEARNED_PERCEPTION.parts, 'exploration': _MULTIMODAL})

VARIANTS: dict[str, Variant] = {v.name: v for v in (
    _gt_nav('gt-nav', 'Table 1 row 1: expert navigation, oracle interaction'),
    _gt_nav('gt-nav-rand-horizon', 'Table 1: expert navigation to a random final horizon',
            expert_random_horizon=True),
    _gt_nav('gt-nav-rand-displacement', 'Table 1: expert navigation to a pose moved +-1 cell',
            expert_displacement_cells=1),
    _gt_nav_transformer('gt-nav-interaction-transformer',
                        'Table 1 with the learned interaction: expert navigation, the object '
                        "interaction transformer with the segmenter's masks"),
    _gt_nav_transformer('gt-nav-interaction-transformer-rand-horizon',
                        'Table 1: gt-nav-interaction-transformer, expert navigation to a random '
                        'final horizon', expert_random_horizon=True),
    _gt_nav_transformer('gt-nav-interaction-transformer-rand-displacement',
                        'Table 1: gt-nav-interaction-transformer, expert navigation to a pose '
                        'moved +-1 cell', expert_displacement_cells=1),
    _gt_nav_transformer('gt-nav-interaction-transformer-oracle-masks',
                        'gt-nav-interaction-transformer with ORACLE ground-truth masks (the '
                        "transformer's actions and types alone)", oracle_masks=True),
    _oracle_explore('oracle-random-explore',
                    'random exploration (Ablation I) and the planner, the baseline of the '
                    "exploration and perception rows"),
    _oracle_explore('no-object-map-waypoints', 'Table 4: - object map waypoints',
                    planner={'use_object_map_waypoints': False}),
    _oracle_explore('no-instance-mask-waypoints', 'Table 4: - instance mask waypoints',
                    planner={'use_instance_mask_waypoints': False}),
    _oracle_explore('no-backup-steps', 'Table 4: - back up steps',
                    planner={'use_backup_steps': False}),
    _oracle_explore('rand-horizon', 'Table 4: + random horizon (no horizon search/backtracking)',
                    execution={'horizon_strategy': 'random'}),
    _oracle_explore('no-parser-alternatives',
                    "beyond the paper, with --subgoals parser: only the target parser's first "
                    'reading (no fallback on its next readings when the map has no sign of it)',
                    execution={'use_parser_alternatives': False}),
    *_LEARNED_EXPLORE,
    _LEARNED_PERCEPTION,
    _LEARNED_PERCEPTION_MULTIMODAL,
)}
DEFAULT_VARIANT = 'oracle-random-explore'
SUBGOAL_SOURCES = ('oracle', 'parser', 'task')
SUBGOAL_PARTS = {
    'oracle': 'oracle (ground-truth subgoals and targets)',
    'parser': 'parser (learned subgoal and target object parsers)',
    'task': 'task (learned task reader: the whole task at once, over the parsers)',
}


def variant(name: str, subgoals: str = 'oracle', seed: int = 0) -> Variant:
    """A variant by name with the subgoal source and seed applied; ValueError lists the names."""
    if name not in VARIANTS:
        raise ValueError(f"unknown variant '{name}' (known: {', '.join(VARIANTS)})")
    if subgoals not in SUBGOAL_SOURCES:
        raise ValueError(f"unknown subgoal source '{subgoals}' "
                         f"(known: {', '.join(SUBGOAL_SOURCES)})")
    base = VARIANTS[name]
    overrides = _merge(base.overrides, {
        'execution_node': {'subgoal_source': subgoals, 'seed': seed},
        'exploration_node': {'seed': seed},
    })
    parts = dict(base.parts)
    parts['subgoals'] = SUBGOAL_PARTS[subgoals]
    return Variant(base.name, base.purpose, overrides, parts)
