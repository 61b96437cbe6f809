"""``policy: multimodal-search``: the multimodal transformer drives, the semantic search decides
when a subgoal is done and takes over when the transformer stops too early (beyond the paper).

Per navigation subgoal: while the target is not where the planner will find it
(:meth:`SemanticSearchPolicy.status`), the transformer's actions are executed; the subgoal ends as
soon as the target is found (on the map, or sighted from close by). A Stop of the transformer
before that hands the rest of the subgoal to the semantic search (walking up to a far sighting,
else frontiers weighted by the location prior). Both keep their own state
from every step (the search its view cones and blocked moves, the transformer its sequence).
"""

from __future__ import annotations

from typing import Any

from .multimodal.policy import MultimodalExplorationPolicy
from .multimodal.policy import from_parameters as multimodal_from_parameters
from .policy import ExplorationObservation, ExplorationPolicy, ExplorationTask
from .semantic_search import SemanticSearchPolicy
from .semantic_search import from_parameters as search_from_parameters


class MultimodalSearchPolicy(ExplorationPolicy):
    """See the module docstring."""

    uses_subgoals = True

    def __init__(self, transformer: MultimodalExplorationPolicy,
                 search: SemanticSearchPolicy) -> None:
        self.transformer = transformer
        self.search = search
        self.frame_horizon_deg = transformer.frame_horizon_deg
        self.driver = 'transformer'
        self.handovers = 0

    def reset(self, task: ExplorationTask) -> None:
        self.transformer.reset(task)
        self.search.reset(task)
        self.search._spins_left = 0  # the transformer makes its own first moves
        self.driver = 'transformer'
        self.handovers = 0

    def start_subgoal(self, index: int) -> None:
        self.transformer.start_subgoal(index)
        self.search.start_subgoal(index)
        self.driver = 'transformer'

    def act(self, observation: ExplorationObservation) -> str:
        pose = self.search.observe(observation)
        status, _ = self.search.status(self.search.subgoal(), observation, pose,
                                       self.search._free(observation))
        if status == 'found' or self.search.steps >= self.search.max_steps:
            action = 'Stop'
        else:
            action = 'Stop'
            if self.driver == 'transformer':
                action = self.transformer.act(observation)
                if action == 'Stop':
                    self.driver = 'search'
                    self.handovers += 1
            if self.driver == 'search':
                action = self.search.decide(pose, observation)
        self.search.record(pose, action)
        return action


def from_parameters(settings: Any) -> ExplorationPolicy:
    """The registered ``multimodal-search`` policy from exploration_node's parameters."""
    transformer = multimodal_from_parameters(settings)
    search = search_from_parameters(settings)
    assert isinstance(transformer, MultimodalExplorationPolicy)
    assert isinstance(search, SemanticSearchPolicy)
    return MultimodalSearchPolicy(transformer, search)
