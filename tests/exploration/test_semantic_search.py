"""The semantic search, its location prior, the multimodal + search combination and the
reading of navigation subgoals, in a grid world (no data, no graph)."""

from __future__ import annotations

import numpy as np

from amslam_common.map_frame import GRID_SIZE, MapPose
from amslam_common.vocabulary import MAP_CHANNELS, NAVIGABLE_CHANNEL
from amslam_exploration.combined import MultimodalSearchPolicy
from amslam_exploration.driver import ExplorationDriver
from amslam_exploration.phase import AgentView, ExplorationPhase, StepMaps
from amslam_exploration.policy import ExplorationObservation, ExplorationSubgoal, ExplorationTask
from amslam_exploration.semantic_search import (
    LocationPrior,
    SemanticSearchPolicy,
    approach_goal,
    opens,
    view_cone,
)
from amslam_exploration.subgoals import InstructionReading, navigation_subgoals
from tests.exploration.test_phase import GridWorld

CLOSE = {'Apple': 400.0}  # a sighting within 1 cell
PRIOR = LocationPrior({'on': {'Apple': {'CounterTop': 30, 'Fridge': 10, 'Sofa': 0}},
                       'near': {'Fridge': {'CounterTop': 8}},
                       'instances': {'CounterTop': 20, 'Fridge': 10, 'Sofa': 5}})
ROOM = (slice(10, 27), slice(10, 27))


class SeeingWorld(GridWorld):
    """A 17 x 17 room; the map shows what lies within 4 cells of the poses visited; an apple at
    ``apple`` is sighted once the agent has stood within 3 cells of it."""

    def __init__(self, apple: tuple[int, int] = (12, 24)) -> None:
        super().__init__()
        self.apple = apple
        self.seen = np.zeros((GRID_SIZE, GRID_SIZE), bool)

    def execute(self, action: str, injected: bool) -> AgentView:
        a = self.agent
        row, col, rot, ok = a.pose.row, a.pose.col, a.pose.rot, True
        if action == 'MoveAhead':
            dr, dc = {0: (-1, 0), 90: (0, 1), 180: (1, 0), 270: (0, -1)}[rot]
            ok = 10 <= row + dr < 27 and 10 <= col + dc < 27
            row, col = (row + dr, col + dc) if ok else (row, col)
        elif action in ('RotateLeft', 'RotateRight'):
            rot = (rot + (90 if action == 'RotateRight' else -90)) % 360
        horizon = a.horizon_deg + {'LookUp': -15, 'LookDown': 15}.get(action, 0)
        self.log.append((action, injected))
        self.agent = AgentView(MapPose(row, col, rot), horizon, a.step_count + 1, False, action,
                               ok)
        return self.agent

    def maps(self, agent: AgentView) -> StepMaps:
        r, c = agent.pose.row, agent.pose.col
        self.seen[max(r - 4, 0):r + 5, max(c - 4, 0):c + 5] = True
        room = np.zeros((GRID_SIZE, GRID_SIZE), bool)
        room[ROOM] = True
        sem = np.zeros((len(MAP_CHANNELS), GRID_SIZE, GRID_SIZE), np.float32)
        counter = np.zeros_like(room)
        counter[10, 20:27] = True
        room &= ~counter
        sem[NAVIGABLE_CHANNEL] = (room & self.seen).astype(np.float32)
        sem[MAP_CHANNELS.index('CounterTop')] = (counter & self.seen).astype(np.float32)
        d = max(abs(r - self.apple[0]), abs(c - self.apple[1]))
        area = 1000 // (1 + d)  # the store keeps the largest mask: the nearest view
        if d <= 3 and area > self.best_area:
            self.sighted = self.sighted | {'Apple'}
            self.sighting = (*agent.pose, area)
            self.best_area = area
        ego = np.zeros((GRID_SIZE, GRID_SIZE), np.float32)
        return StepMaps(room & self.seen, ego, sem,
                        {'Apple': self.sighting} if 'Apple' in self.sighted else {})


def run(policy, world, subgoals):  # type: ignore[no-untyped-def]
    world.sighted = frozenset()
    world.best_area = 0
    driver = ExplorationDriver(policy)
    return driver, ExplorationPhase(driver, world).run(ExplorationTask('g', subgoals))


def test_prior_weights() -> None:
    w = PRIOR.weights('Apple')
    assert w['CounterTop'] > w['Fridge'] > w['Sofa'] == 0
    assert set(PRIOR.weights('Fridge')) == {'CounterTop'}
    assert PRIOR.weights('Unknown') == {}


def test_opens_and_view_cone() -> None:
    assert opens('Fridge') and opens('Cabinet') and not opens('CounterTop') and not opens('')
    cone = view_cone(MapPose(18, 18, 0), GRID_SIZE, 4)
    assert cone[14, 18] and cone[14, 16] and not cone[19, 18] and not cone[18, 19]


def test_search_finds_the_apple_and_stops() -> None:
    world = SeeingWorld()
    policy = SemanticSearchPolicy(PRIOR, max_steps=60, close_areas=CLOSE)
    _, result = run(policy, world, (ExplorationSubgoal('go to the counter', None, 'Apple',
                                                       'CounterTop'),))
    assert result.stop_reason == 'stop'
    assert 'Apple' in world.sighted and world.best_area >= CLOSE['Apple']  # walked up to it
    assert policy.notes[-1].endswith('found')
    assert result.policy_steps < 60


def test_search_stops_at_once_when_the_target_is_in_sight_from_close_by() -> None:
    world = SeeingWorld(apple=(10, 22))  # on the counter, right ahead of the start
    world.agent = AgentView(MapPose(11, 22, 0), 30, 0)
    _, result = run(SemanticSearchPolicy(PRIOR, close_areas=CLOSE), world,
                    (ExplorationSubgoal('x', None, 'Apple', ''),) * 2)
    assert result.stop_reason == 'stop' and result.policy_steps == 0


def test_a_far_sighting_is_approached_along_its_line_of_sight() -> None:
    free = np.zeros((GRID_SIZE, GRID_SIZE), bool)
    free[10:27, 18] = True
    assert approach_goal(MapPose(26, 18, 0), free) == MapPose(16, 18, 0)  # 10 cells at most
    assert approach_goal(MapPose(18, 18, 0), free) == MapPose(10, 18, 0)
    assert approach_goal(MapPose(10, 18, 0), free) is None  # blocked right ahead: close
    assert approach_goal(MapPose(13, 18, 0), free, close=3) is None
    free[17, 18] = False  # the cell right ahead is not in the post-processed map, but passable
    raw = free.copy()
    raw[17, 18] = True
    assert approach_goal(MapPose(18, 18, 0), free) is None
    assert approach_goal(MapPose(18, 18, 0), free, raw) == MapPose(10, 18, 0)


def test_search_stops_at_a_closed_container_and_after_its_step_cap() -> None:
    world = SeeingWorld(apple=(0, 0))  # never sighted
    policy = SemanticSearchPolicy(PRIOR, max_steps=6)
    _, result = run(policy, world, (ExplorationSubgoal('x', None, 'Apple', 'Fridge'),))
    assert result.stop_reason == 'stop' and result.policy_steps == 6
    obs = ExplorationObservation(MapPose(18, 18, 0), 30, sighted=frozenset({'Fridge'}))
    assert policy.found(ExplorationSubgoal('x', None, 'Apple', 'Fridge'), obs)
    assert not policy.found(ExplorationSubgoal('x', None, 'Apple', 'CounterTop'),
                            ExplorationObservation(MapPose(18, 18, 0), 30,
                                                   sighted=frozenset({'CounterTop'})))


class StopAtOnce:
    frame_horizon_deg = None
    calls = 0

    def reset(self, task):  # type: ignore[no-untyped-def]
        pass

    def start_subgoal(self, index):  # type: ignore[no-untyped-def]
        pass

    def act(self, observation):  # type: ignore[no-untyped-def]
        self.calls += 1
        return 'Stop'


def test_combination_hands_over_to_the_search_after_an_early_stop() -> None:
    world = SeeingWorld()
    transformer = StopAtOnce()
    policy = MultimodalSearchPolicy(transformer, SemanticSearchPolicy(PRIOR, max_steps=60,
                                                                      close_areas=CLOSE))  # type: ignore[arg-type]
    _, result = run(policy, world, (ExplorationSubgoal('x', None, 'Apple', 'CounterTop'),))
    assert transformer.calls == 1 and policy.handovers == 1
    assert 'Apple' in world.sighted and result.stop_reason == 'stop'


def test_navigation_subgoals_from_a_reader() -> None:
    def read(text: str, following: str) -> InstructionReading:
        nav = text.startswith('go')
        return InstructionReading(nav, 'Apple' if nav else '', 'None' if nav else '')

    subgoals = navigation_subgoals(['go left', 'pick up the apple', '', 'go right', 'put'],
                                   read)
    assert [(s.instruction, s.next_instruction, s.target, s.container) for s in subgoals] == [
        ('go left', 'pick up the apple', 'Apple', ''), ('go right', 'put', 'Apple', '')]



def test_cells_visited_past_the_map_edge_are_left_out() -> None:
    """The agent can walk off the 37 x 37 map (a real episode did, at row 37): the free
    cells are the map's, the visited ones within it."""
    policy = SemanticSearchPolicy(LocationPrior({}))
    policy.visited = {(18, 18), (GRID_SIZE, 5), (-1, 3), (4, GRID_SIZE + 2)}
    nav = np.zeros((GRID_SIZE, GRID_SIZE), bool)
    obs = ExplorationObservation(map_pose=(18, 18, 0), horizon_deg=30,
                                 explored_area=np.zeros((GRID_SIZE, GRID_SIZE), np.float32),
                                 navigable=nav)
    free = policy._free(obs)
    assert free is not None and free.shape == nav.shape
    assert free.sum() == 1 and free[18, 18]
