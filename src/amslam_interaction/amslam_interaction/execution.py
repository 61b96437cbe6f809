"""The execution phase as a state machine over a small robot interface (no rclpy).

For every subgoal in order:

- **Navigation** (GotoLocation), ``navigation='planner'``: ask the planner for a waypoint and the
  Dijkstra actions from the current map pose (on the map of the latest step), execute them (a
  failed MoveAhead re-plans from where the agent is, at most ``max_replans`` times, and every
  MoveAhead found blocked this phase is a transition the path must avoid), then decide the
  horizon: ``horizon_strategy='search'`` sweeps {60, 45, 30, 15, 0, -15} and settles on the
  horizon with the largest target mask of confidence > 0.8 (the container's when the target is
  never seen; 30 when nothing is), ``'random'`` draws one horizon from
  {60, ..., -30} with a seeded RNG (no search, no backtracking).
  When the planner answers NOT_OBSERVED (no sign of the target nor its container on the map)
  and the subgoal carries the target parser's other readings (``alternatives``), the first
  reading the map has a sign of is navigated to instead (``use_parser_alternatives``; the
  interactions after it then act on that reading's target): a scene-aware choice among the
  readings the language leaves open ("the TV stand" is a Dresser, a Shelf or a TVStand).
  ``navigation='expert'`` (ORACLE) executes the simulator expert's actions to the subgoal's
  interaction pose (optionally displaced / at a random horizon) and keeps its final horizon:
  the expert's pose is the whole point of the "GT navigation" variants, so there is no search
  and no backtracking. The expert also moves between the actions of an interaction subgoal: an
  action after a subgoal's first that cannot be done where the agent stands is retried once
  after the expert's navigation from there (unperturbed), unless ``expert_renavigation`` is
  off (the expert only navigates: the Table 1 rows of the learned interaction).
- **Interaction**: the interaction policy turns the subgoal into low-level actions with the
  object type of each mask; each is executed with the mask source's mask. A closed-loop policy
  (the learned transformer) is asked for one action at a time on the current view instead,
  until it ends the subgoal (at most ``max_policy_steps`` asks); its mask falls back on the
  step's alternative types, and a failed action is asked for again at the next horizon. When
  one fails (or no mask is to be had), the agent backtracks to the next horizon of h*, h*+15,
  h*-15 (clipped) and goes on from the failed action (3 tries in all; the current horizon first
  when it is one of them).
- **Another instance** (``instance_retries``): an action the simulator refuses for its mask (a
  ``bad interact mask``: the instance under it is out of reach, or is not one the action can
  take) is tried again at once with the mask of another instance of the same type in view (the
  mask source passes over the instances already tried), at most ``instance_retries`` more.
- **Approach** (``approach_moves``, planner navigation only): when every instance in view was
  refused for its mask, the agent walks towards the first of them (sidesteps to keep it in the
  middle of the view) and tries the action again once the growth of its mask says it is within
  reach, a MoveAhead is blocked, or after ``approach_moves`` moves (:mod:`.approach`); once
  per interaction subgoal. The waypoint of a small object is where it was seen, which can be
  metres away.
- **Revisiting the reading** (``revisit_readings``): when an interaction fails at its first
  action (its object is in view at none of the horizons tried, or every instance in view was
  refused: nothing in the world changed) and the navigation before it carries
  other (target, container) readings, the phase chooses the first of them that the agent's
  observations show: its first action's mask is to be had at one of the horizons tried (a
  Knife was read, a ButterKnife lies there); with ``navigation='planner'``, a reading not in
  view is navigated to when the map has a sign of it. The interaction then runs on that reading
  (at most ``max_reading_revisits`` readings per subgoal).
- **Empty hands** (``skip_empty_handed``): a PutObject or SliceObject while the agent holds
  nothing cannot succeed, and each try would be a failed action of the episode's 10 (the
  backtracking tries three horizons): it is not executed, the step counts as failed. "Holding
  nothing" is the agent's own record (no pickup succeeded since the last put; the agent state's
  held id says the same), not ground truth about the scene.
- **One name for one object**: when the phase takes another reading of a navigation's target
  (by the map, or by a revisit), the later subgoals that named the first reading's type name
  the chosen one instead (their targets, receptacles and readings): the same object is carried
  through the task.

A subgoal that fails is logged and the phase goes on with the next one. The phase stops when the
subgoals are done, or before a step once the episode has ``max_failures`` failures or
``max_steps`` steps (the simulator ends the episode there too), or when the robot raises
:class:`RobotError` (stop reason ``error``). Every subgoal gets one log line.
"""

from __future__ import annotations

import itertools
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from amslam_common.map_frame import MapPose
from amslam_mapping.observations import Detection
from amslam_planning.horizon_search import (
    HorizonSearch,
    backtrack_horizons,
    horizon_actions,
    random_horizon,
)

from .approach import LOOK_DOWN_ROW, ReachEstimate, approach_actions, centroid
from .interaction_policy import (
    ClosedLoopPolicy,
    InteractionContext,
    InteractionPlanError,
    InteractionPolicy,
    InteractionStep,
    MaskSource,
)
from .subgoal_source import Subgoal

HORIZON_UNKNOWN = -1000
BAD_MASK = 'bad interact mask'
"""How the simulator's message of an action refused for its mask begins."""
NEEDS_HELD_OBJECT = frozenset({'PutObject', 'SliceObject'})
"""Actions that cannot succeed with empty hands (``skip_empty_handed``)."""
NAVIGATIONS = ('planner', 'expert')
HORIZON_STRATEGIES = ('search', 'random')
DONE, FAILURES, STEPS, ERROR = 'done', 'failures', 'steps', 'error'
NOT_OBSERVED = 'NOT_OBSERVED'  # the planner's error code for a target with no sign on the map


@dataclass(frozen=True)
class RobotState:
    """The agent after a step (world frame, as AgentState)."""

    x: float
    y: float
    rotation: int
    horizon: int
    step_count: int = 0
    failure_count: int = 0
    episode_done: bool = False
    held_type: str = ''
    held_id: str = ''


@dataclass(frozen=True)
class StepOutcome:
    success: bool
    message: str
    state: RobotState


@dataclass(frozen=True)
class WaypointInfo:
    """A waypoint the phase used (map frame; horizon decided on arrival)."""

    row: int
    col: int
    rotation: int
    horizon: int
    source: str
    reason: str


@dataclass(frozen=True)
class PlanOutcome:
    success: bool
    message: str
    error_code: str = ''
    waypoint: WaypointInfo | None = None
    actions: tuple[str, ...] = ()


@dataclass(frozen=True)
class ExpertOutcome:
    success: bool
    message: str
    actions: tuple[str, ...] = ()
    goal_x: float = 0.0
    goal_y: float = 0.0
    goal_rotation: int = 0
    goal_horizon: int = 30


class RobotError(RuntimeError):
    """The robot could not do what was asked (a service did not answer): the phase ends with
    stop reason ``error``, keeping the log so far."""


class Robot(ABC):
    """What the phase needs from the world: the node implements it with services.

    Methods raise :class:`RobotError` when the world cannot be reached.
    """

    @abstractmethod
    def state(self) -> RobotState:
        """The current state."""

    def begin_subgoal(self, subgoal: Subgoal) -> None:  # noqa: B027 - optional hook
        """The phase starts working on ``subgoal`` (the node tells the graph, for viewers)."""

    @abstractmethod
    def step(self, action: str, mask: np.ndarray | None = None) -> StepOutcome:
        """Execute one action (interactions with a ``bool [H, W]`` mask)."""

    @abstractmethod
    def plan(self, target: str, container: str, start: MapPose,
             blocked: Sequence[tuple[int, int, int]] = ()) -> PlanOutcome:
        """Waypoint and actions for a target class, on the map of the latest step, avoiding
        the MoveAhead transitions ``(row, col, rot)`` in ``blocked``."""

    @abstractmethod
    def expert_navigation(self, subgoal_index: int, displacement_cells: int,
                          random_horizon: bool, seed: int) -> ExpertOutcome:
        """ORACLE: the expert's actions to a navigation subgoal's interaction pose."""

    def expert_route_to_action(self, action: str, object_id: str,
                               object_type: str) -> ExpertOutcome:
        """ORACLE: the expert's actions to where ``action`` succeeds now on ``object_id`` (or
        on any ``object_type`` when the id is empty); robots without it answer that they cannot."""
        return ExpertOutcome(False, 'this robot has no expert route to an action')

    @abstractmethod
    def world_to_map(self, x: float, y: float, rotation: int) -> MapPose:
        """A world pose in the map frame of this episode."""

    def map_pose(self) -> MapPose:
        s = self.state()
        return self.world_to_map(s.x, s.y, s.rotation)


@dataclass(frozen=True)
class ExecutionConfig:
    """Variant switches of the phase (execution_node parameters)."""

    navigation: str = 'planner'
    expert_displacement_cells: int = 0
    expert_random_horizon: bool = False
    horizon_strategy: str = 'search'
    seed: int = 0
    max_steps: int = 1000
    max_failures: int = 10
    max_replans: int = 3
    use_parser_alternatives: bool = True
    revisit_readings: bool = True
    max_reading_revisits: int = 2
    instance_retries: int = 2
    approach_moves: int = 8
    expert_renavigation: bool = True
    max_policy_steps: int = 12
    skip_empty_handed: bool = True

    def __post_init__(self) -> None:
        if self.navigation not in NAVIGATIONS:
            raise ValueError(f"navigation '{self.navigation}' is not one of "
                             f"{', '.join(NAVIGATIONS)}")
        if self.horizon_strategy not in HORIZON_STRATEGIES:
            raise ValueError(f"horizon_strategy '{self.horizon_strategy}' is not one of "
                             f"{', '.join(HORIZON_STRATEGIES)}")
        if self.expert_displacement_cells < 0:
            raise ValueError('expert_displacement_cells must be >= 0')
        if self.max_steps < 1 or self.max_failures < 1 or self.max_replans < 0:
            raise ValueError('max_steps and max_failures must be >= 1, max_replans >= 0')
        if self.max_reading_revisits < 0 or self.instance_retries < 0 or self.approach_moves < 0:
            raise ValueError('max_reading_revisits, instance_retries and approach_moves must be '
                             '>= 0')
        if self.max_policy_steps < 1:
            raise ValueError('max_policy_steps must be >= 1')


@dataclass
class ExecutionResult:
    stop_reason: str
    subgoals_total: int
    subgoals_completed: int
    log: list[str] = field(default_factory=list)
    waypoints: list[WaypointInfo] = field(default_factory=list)

    @property
    def message(self) -> str:
        return (f'{self.subgoals_completed} of {self.subgoals_total} subgoals completed; '
                f'stopped: {self.stop_reason}')


class _BudgetSpentError(Exception):
    """The episode's step or failure budget is spent."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass
class _NavigationContext:
    """What the last navigation subgoal left for the interactions after it."""

    target: str = ''
    container: str = ''
    tries: list[int] = field(default_factory=list)
    object_ids: tuple[str, ...] = ()
    index: int = -1
    interactions: int = 0
    alternatives: tuple[tuple[str, str], ...] = ()
    tried: list[tuple[str, str]] = field(default_factory=list)


class ExecutionPhase:
    """Runs the subgoals of one task through a robot, a mask source and a policy."""

    def __init__(self, robot: Robot, masks: MaskSource, policy: InteractionPolicy,
                 config: ExecutionConfig | None = None) -> None:
        self.robot = robot
        self.masks = masks
        self.policy = policy
        self.config = config or ExecutionConfig()
        self._episode_key: tuple[int, ...] = ()
        self._subgoals: list[Subgoal] = []
        self.rng = np.random.default_rng(self._seed_sequence())
        self._notes: list[str] = []
        self._nav = _NavigationContext()
        self._waypoints: list[WaypointInfo] = []
        self._blocked: list[tuple[int, int, int]] = []
        self._last_action = ''
        self._renamed: dict[str, str] = {}
        self._approach_left = True

    # -- the phase ------------------------------------------------------------------------------
    def run(self, subgoals: Sequence[Subgoal], episode_key: Sequence[int] = ()) -> ExecutionResult:
        """Every subgoal in order; see the module docstring.

        ``episode_key`` (e.g. the task's split index and seed) enters every random draw with
        the configured seed, so that episodes draw independently and reproducibly.
        """
        self._episode_key = tuple(int(k) for k in episode_key)
        self.rng = np.random.default_rng(self._seed_sequence())
        self._subgoals = list(subgoals)
        self._nav = _NavigationContext()
        self._waypoints = []
        self._blocked = []
        self._renamed = {}
        result = ExecutionResult(DONE, len(subgoals), 0)
        for sg in subgoals:
            self._notes = []
            sg = self._with_names(sg)
            self.robot.begin_subgoal(sg)
            start_steps = self.robot.state().step_count
            try:
                ok = self._navigate(sg) if sg.is_navigation else self._interact(sg)
            except _BudgetSpentError as stop:
                result.stop_reason = stop.reason
                result.log.append(self._line(sg, False, start_steps,
                                             f'stopped: {self._stop_words(stop.reason)}'))
                break
            except RobotError as err:
                result.stop_reason = ERROR
                result.log.append(self._line(sg, False, start_steps, f'error: {err}'))
                break
            result.subgoals_completed += int(ok)
            result.log.append(self._line(sg, ok, start_steps))
        result.waypoints = list(self._waypoints)
        return result

    def _seed_sequence(self, *extra: int) -> np.random.SeedSequence:
        return np.random.SeedSequence([self.config.seed, *self._episode_key, *extra])

    def _expert_seed(self, subgoal_index: int) -> int:
        """A well-mixed seed for the expert's perturbations of one navigation subgoal (small
        consecutive seeds make numpy's first draws alike)."""
        return int(self._seed_sequence(subgoal_index).generate_state(1)[0])

    def _line(self, sg: Subgoal, ok: bool, start_steps: int, end: str = '') -> str:
        try:
            steps = self.robot.state().step_count - start_steps
        except RobotError:
            steps = 0
        status = end or ('done' if ok else 'failed')
        notes = '; '.join(self._notes)
        return (f'[{sg.index}] {sg.describe()} ({sg.source}): {status} after {steps} steps'
                + (f': {notes}' if notes else ''))

    def _stop_words(self, reason: str) -> str:
        if reason == FAILURES:
            return f'{self.config.max_failures} failures'
        return f'{self.config.max_steps} steps (or the episode ended)'

    def _note(self, text: str) -> None:
        self._notes.append(text)

    # -- stepping -------------------------------------------------------------------------------
    def _check_budget(self) -> None:
        s = self.robot.state()
        if s.failure_count >= self.config.max_failures:
            raise _BudgetSpentError(FAILURES)
        if s.step_count >= self.config.max_steps or s.episode_done:
            raise _BudgetSpentError(STEPS)

    def _step(self, action: str, mask: np.ndarray | None = None) -> StepOutcome:
        self._check_budget()
        self._last_action = action
        return self.robot.step(action, mask)

    def _run_actions(self, actions: Sequence[str]) -> StepOutcome | None:
        """Execute navigation actions; the first failed outcome, or None if all succeeded."""
        for action in actions:
            out = self._step(action)
            if not out.success:
                return out
        return None

    def _look_to(self, horizon: int) -> bool:
        out = self._run_actions(horizon_actions(self.robot.state().horizon, horizon))
        if out is not None:
            self._note(f'could not reach horizon {horizon}: {out.message}')
        return out is None

    # -- navigation -----------------------------------------------------------------------------
    def _navigate(self, sg: Subgoal) -> bool:
        first_plan = None
        if self.config.navigation == 'planner':
            sg, first_plan = self._observed_reading(sg)
        self._nav = _NavigationContext(sg.target, sg.container, object_ids=sg.object_ids,
                                       index=sg.index, alternatives=sg.alternatives,
                                       tried=[(sg.target, sg.container)])
        if self.config.navigation == 'expert':
            arrived = self._navigate_expert(sg)
        else:
            arrived = self._navigate_planner(sg, first_plan)
        if not self._nav.tries:
            h = self.robot.state().horizon
            search = self.config.navigation == 'planner' and self.config.horizon_strategy == (
                'search')
            self._nav.tries = backtrack_horizons(h) if search else [h]
        return arrived

    def _observed_reading(self, sg: Subgoal) -> tuple[Subgoal, PlanOutcome | None]:
        """``sg``, or its first alternative reading the map has a sign of when it has none of
        ``sg``'s target and container (the planner's NOT_OBSERVED), with the plan already made
        for the reading returned (None when none was asked for)."""
        if not (self.config.use_parser_alternatives and sg.alternatives and sg.target):
            return sg, None
        first = self.robot.plan(sg.target, sg.container, self.robot.map_pose(),
                                tuple(self._blocked))
        if first.success or first.error_code != NOT_OBSERVED:
            return sg, first
        for target, container in sg.alternatives:
            plan = self.robot.plan(target, container, self.robot.map_pose(), tuple(self._blocked))
            if plan.success or plan.error_code != NOT_OBSERVED:
                self._note(f'no sign of {sg.target} (in {sg.container or "nothing"}) on the map; '
                           f"the {sg.source}'s reading {target} (in {container or 'nothing'}) "
                           'instead')
                self._rename(sg.target, target)
                return replace(sg, target=target, container=container), plan
        self._note(f"no sign of {sg.target} nor of the {sg.source}'s {len(sg.alternatives)} "
                   'other readings on the map')
        return sg, first

    def _navigate_expert(self, sg: Subgoal) -> bool:
        cfg = self.config
        route = self.robot.expert_navigation(sg.index, cfg.expert_displacement_cells,
                                             cfg.expert_random_horizon, self._expert_seed(sg.index))
        if not route.success:
            self._note(f'ORACLE expert navigation refused: {route.message}')
            return False
        failed = self._run_actions(route.actions)
        goal = self.robot.world_to_map(route.goal_x, route.goal_y, route.goal_rotation)
        self._waypoints.append(WaypointInfo(
            goal.row, goal.col, goal.rot, route.goal_horizon, 'expert',
            f'ORACLE expert navigation to ({route.goal_x:.2f}, {route.goal_y:.2f}, '
            f'{route.goal_rotation}, h {route.goal_horizon}), displacement '
            f'{cfg.expert_displacement_cells}, random horizon {cfg.expert_random_horizon}'))
        if failed is not None:
            self._note(f'ORACLE expert action {failed.message} failed')
            return False
        h = self.robot.state().horizon
        self._nav.tries = [h]
        self._note(f'ORACLE expert navigation: {len(route.actions)} actions, horizon {h}')
        return True

    def _navigate_planner(self, sg: Subgoal, first_plan: PlanOutcome | None = None) -> bool:
        """Plan, move (re-planning around failed moves), then decide the horizon; ``first_plan``:
        the plan from here already made for ``sg`` (used as the first attempt's)."""
        if not sg.target:
            self._note('no target object to navigate to')
            return False
        waypoint: WaypointInfo | None = None
        for attempt in range(self.config.max_replans + 1):
            plan = first_plan if attempt == 0 and first_plan is not None else self.robot.plan(
                sg.target, sg.container, self.robot.map_pose(), tuple(self._blocked))
            if not plan.success:
                self._note(f'plan failed: {plan.error_code}: {plan.message}')
                return False
            if waypoint is None:
                waypoint = plan.waypoint
                self._note(f'waypoint {self._where(plan.waypoint)}, {len(plan.actions)} actions')
            failed = self._run_actions(plan.actions)
            if failed is None:
                break
            here = self.robot.map_pose()
            if self._last_action == 'MoveAhead':
                self._blocked.append((int(here.row), int(here.col), int(here.rot)))
            self._note(f'move failed at {tuple(here)}: {failed.message}'
                       + ('; re-planning around it' if attempt < self.config.max_replans else ''))
        else:
            self._note(f'gave up after {self.config.max_replans} re-plans')
            self._record(waypoint, HORIZON_UNKNOWN)
            return False
        h = self._choose_horizon(sg)
        self._record(waypoint, h)
        return True

    @staticmethod
    def _where(wp: WaypointInfo | None) -> str:
        if wp is None:
            return '?'
        return f'({wp.row}, {wp.col}, {wp.rotation}) from {wp.source}'

    def _record(self, wp: WaypointInfo | None, horizon: int) -> None:
        if wp is not None:
            self._waypoints.append(WaypointInfo(wp.row, wp.col, wp.rotation, horizon, wp.source,
                                                wp.reason))

    def _choose_horizon(self, sg: Subgoal) -> int:
        if self.config.horizon_strategy == 'random':
            h = random_horizon(self.rng)
            self._look_to(h)
            self._nav.tries = [self.robot.state().horizon]
            self._note(f'random horizon {h} (no search, no backtracking)')
            return h
        fallback = (sg.container,) if sg.container else ()
        search = HorizonSearch(sg.target, self.robot.state().horizon, fallback_types=fallback)
        types = (sg.target, *fallback)
        search.observe(self.masks.detect(types))
        while (action := search.next_action()) is not None:
            out = self._step(action)
            if not out.success:
                self._note(f'horizon search {action} failed: {out.message}')
                search.horizon = self.robot.state().horizon
                break
            search.observe(self.masks.detect(types))
        h_star = search.best_horizon
        if self.robot.state().horizon != h_star:
            self._look_to(h_star)
        scored = search.scored_type
        scores = search.scores[scored] if scored else {}
        self._note(f'horizon search: h* {h_star} by '
                   f"{scored or 'default (nothing seen)'} {dict(sorted(scores.items()))}")
        self._nav.tries = backtrack_horizons(h_star)
        return h_star

    # -- interaction ----------------------------------------------------------------------------
    def _try_order(self) -> list[int]:
        tries = self._nav.tries or [self.robot.state().horizon]
        current = self.robot.state().horizon
        if current in tries:
            tries = [current, *(h for h in tries if h != current)]
        return tries

    def _interact(self, sg: Subgoal) -> bool:
        ok, done = self._interact_once(sg)
        revisits = 0
        closed_loop = isinstance(self.policy, ClosedLoopPolicy)  # reads no target: no revisit
        while (not ok and done == 0 and self.config.revisit_readings
               and not closed_loop
               and revisits < self.config.max_reading_revisits):
            reading = self._revisit(sg)
            if reading is None:
                break
            revisits += 1
            sg = self._reread(self._with_names(sg), *reading)
            ok, done = self._interact_once(sg)
        return ok

    def _interact_once(self, sg: Subgoal) -> tuple[bool, int]:
        """Run one interaction subgoal on the current reading: (succeeded, how many of its
        actions succeeded)."""
        s = self.robot.state()
        # the instance the navigation went for is the first interaction's (the expert's first
        # action after it); a later subgoal without a navigation of its own does not inherit it
        lead = self._nav.object_ids if self._nav.interactions == 0 else ()
        self._nav.interactions += 1
        self._approach_left = True  # one approach per interaction subgoal (each try is a failure)
        ctx = InteractionContext(s.held_type, s.held_id, self._nav.target, self._nav.container,
                                 lead)
        if isinstance(self.policy, ClosedLoopPolicy):
            return self._interact_closed_loop(self.policy, sg, ctx)
        try:
            steps = self.policy.plan(sg, ctx)
        except InteractionPlanError as err:
            self._note(f'{self.policy.name} interaction policy: {err}')
            return False, 0
        self._note(f'{self.policy.name} policy: ' + ', '.join(str(st) for st in steps))
        done = 0
        for h in self._try_order():
            if self.robot.state().horizon != h and not self._look_to(h):
                continue
            done = self._run_steps(steps, done, ctx, h)
            if done == len(steps):
                self._note(f'all {len(steps)} actions succeeded at horizon {h}')
                return True, done
        self._note(f'failed at {steps[done]} after trying horizons {self._try_order()}')
        return False, done

    def _interact_closed_loop(self, policy: ClosedLoopPolicy, sg: Subgoal,
                              ctx: InteractionContext) -> tuple[bool, int]:
        """One action at a time from a closed-loop policy, on the current view: an action that
        fails, or whose mask is not to be had, is asked for again at the next horizon of the
        backtracking (h*, h*+15, h*-15). Done when the policy ends the subgoal after at least
        one action; failed when the horizons are spent or after ``max_policy_steps`` asks."""
        try:
            policy.start(sg, ctx)
        except InteractionPlanError as err:
            self._note(f'{policy.name} interaction policy: {err}')
            return False, 0
        done: list[str] = []
        asked = 0
        for h in self._try_order():
            if self.robot.state().horizon != h and not self._look_to(h):
                continue
            while asked < self.config.max_policy_steps:
                asked += 1
                try:
                    step = policy.next_step()
                except InteractionPlanError as err:
                    self._note(f'{policy.name} interaction policy: {err}')
                    return False, len(done)
                if step is None:
                    self._note(f'{policy.name} policy: ' + ', '.join([*done, 'End']))
                    return bool(done), len(done)
                acted = self._try_closed_loop_step(step, h)
                if acted is None:
                    break
                policy.done(acted)
                done.append(str(acted))
        self._note(f'{policy.name} policy: ' + ', '.join(done or ['nothing'])
                   + f'; failed after {asked} asks at horizons {self._try_order()}')
        return False, len(done)

    def _try_closed_loop_step(self, step: InteractionStep, horizon: int
                              ) -> InteractionStep | None:
        """Execute ``step`` with the mask of its type, else of the first of its alternatives
        to be had; the step as done (with the type masked), or None if it was not done."""
        for object_type in (step.object_type, *step.alternatives):
            det = self.masks.mask(object_type)
            if det is None:
                continue
            out = self._step(step.action, det.mask)
            if not out.success:
                self._note(f'h {horizon}: {step.action} {object_type} failed: {out.message}')
                return None
            return replace(step, object_type=object_type, alternatives=())
        self._note(f'h {horizon}: no mask of {step.object_type}'
                   + (f' nor {", ".join(step.alternatives)}' if step.alternatives else '')
                   + f' ({self.masks.last_message})')
        return None

    # -- revisiting the reading -----------------------------------------------------------------
    def _rename(self, old: str, new: str) -> None:
        """Later subgoals name ``new`` where they named ``old``."""
        if not old or not new or old == new:
            return
        for key, value in list(self._renamed.items()):
            if value == old:
                self._renamed[key] = new
        self._renamed[old] = new
        self._renamed.pop(new, None)

    def _with_names(self, sg: Subgoal) -> Subgoal:
        """``sg`` with the renames chosen so far applied (its readings too)."""
        if not self._renamed:
            return sg
        name = self._renamed.get
        first = (name(sg.target, sg.target), sg.container)
        alternatives = []
        for target, container in sg.alternatives:
            pair = (name(target, target), container)
            if pair != first and pair not in alternatives:
                alternatives.append(pair)
        return replace(sg, target=first[0], receptacle=name(sg.receptacle, sg.receptacle),
                       alternatives=tuple(alternatives))

    def _untried(self) -> list[tuple[str, str]]:
        name = self._renamed.get
        out = []
        for target, container in self._nav.alternatives:
            pair = (name(target, target), container)
            if pair not in self._nav.tried and pair not in out:
                out.append(pair)
        return out

    def _revisit(self, sg: Subgoal) -> tuple[str, str] | None:
        """Choose another reading of the last navigation's target by what the agent sees (or,
        with the planner, by what its map shows, going there); None when there is none."""
        candidates = self._untried()
        if not candidates or self._nav.index < 0:
            return None
        s = self.robot.state()
        for h in self._try_order():
            if self.robot.state().horizon != h and not self._look_to(h):
                continue
            for target, container in candidates:
                ctx = InteractionContext(s.held_type, s.held_id, target, container)
                try:
                    first = self.policy.plan(self._reread(sg, target, container), ctx)[0]
                except (InteractionPlanError, IndexError):
                    continue
                if self.masks.mask(first.object_type) is not None:
                    self._note(f'revisited the reading: {first.object_type} in view at h {h}, '
                               f'{target} (in {container or "nothing"}) instead of '
                               f'{self._nav.target}')
                    return self._take(target, container)
        if self.config.navigation == 'planner':
            return self._renavigate_reading(candidates)
        self._note(f'none of the {len(candidates)} other readings in view')
        return None

    @staticmethod
    def _reread(sg: Subgoal, target: str, container: str) -> Subgoal:
        """``sg`` on the reading (target, container) of the navigation before it, where it named
        the first reading's objects itself (a task reading names them; a parser's does not)."""
        if sg.type in ('PickupObject', 'SliceObject', 'ToggleObject') and sg.target:
            return replace(sg, target=target,
                           container=container if sg.container else sg.container)
        if sg.type == 'PutObject' and sg.receptacle:
            return replace(sg, receptacle=target)
        return sg

    def _take(self, target: str, container: str) -> tuple[str, str]:
        self._nav.tried.append((target, container))
        self._rename(self._nav.target, target)
        self._nav.target, self._nav.container = target, container
        return target, container

    def _renavigate_reading(self, candidates: Sequence[tuple[str, str]]
                            ) -> tuple[str, str] | None:
        for target, container in candidates:
            plan = self.robot.plan(target, container, self.robot.map_pose(), tuple(self._blocked))
            if not plan.success:
                self._nav.tried.append((target, container))
                continue
            self._note(f'revisited the reading: to {target} (in {container or "nothing"}) on the '
                       'map')
            goal = Subgoal(self._nav.index, 'GotoLocation', target, container, source='revisit')
            arrived = self._navigate_planner(goal, plan)
            reading = self._take(target, container)
            return reading if arrived else None
        return None

    def _run_steps(self, steps: Sequence[InteractionStep], start: int, ctx: InteractionContext,
                   horizon: int) -> int:
        """Execute ``steps[start:]``; the index of the first that failed (len if none did).

        With ``navigation='expert'`` a step after the first that cannot be done where the agent
        stands is tried once more after the expert's navigation from here (the expert moves
        between the actions of a subgoal too, e.g. to take a bowl out of the cabinet it opened).
        """
        renavigated: set[int] = set()
        k = start
        while k < len(steps):
            if self._try_step(steps[k], ctx, horizon):
                k += 1
                continue
            if k == 0 or k in renavigated or not self._renavigate(steps[k], ctx):
                return k
            renavigated.add(k)
        return len(steps)

    def _try_step(self, st: InteractionStep, ctx: InteractionContext, horizon: int) -> bool:
        """Execute ``st`` with its type's mask; refused for the mask, with another instance's
        (``instance_retries``), then closer to the first refused one (``approach_moves``)."""
        if self.config.skip_empty_handed and st.action in NEEDS_HELD_OBJECT:
            state = self.robot.state()
            if not state.held_id and not state.held_type:
                self._note(f'h {horizon}: {st} not tried: holding nothing (it cannot succeed)')
                return False
        prefer = st.object_id or (ctx.held_id if st.reacquire else '')
        tried: list[str] = []
        refused: Detection | None = None
        while True:
            det = self.masks.mask(st.object_type, prefer, tuple(tried))
            if det is None:
                self._note(f"h {horizon}: no {'other ' if tried else ''}{st.object_type} mask "
                           f'({self.masks.last_message})')
                return refused is not None and self._approach(st, refused)
            out = self._step(st.action, det.mask)
            if out.success:
                return True
            self._note(f'h {horizon}: {st} failed: {out.message}')
            if not out.message.startswith(BAD_MASK):
                return False
            refused = refused or det
            if det.object_id is None or len(tried) >= self.config.instance_retries:
                return self._approach(st, refused)
            tried.append(det.object_id)

    def _approach(self, st: InteractionStep, refused: Detection) -> bool:
        """Walk towards the refused instance and try ``st`` again (module docstring)."""
        if (self.config.navigation != 'planner' or self.config.approach_moves <= 0
                or not self._approach_left):
            return False
        self._approach_left = False
        det, estimate, moves = refused, ReachEstimate(int(refused.mask.sum())), 0
        why = f'{self.config.approach_moves} moves made'
        while moves < self.config.approach_moves:
            actions = approach_actions(det.mask)
            blocked = self._approach_move(actions)
            moves += 1
            if blocked:
                why = 'blocked ahead'
            low = centroid(det.mask)[0] > LOOK_DOWN_ROW
            if low and self.robot.state().horizon < 60:
                self._step('LookDown')  # it sinks in the view as the agent nears it
            found = self.masks.mask(st.object_type, det.object_id or '')
            if found is None and not low and self.robot.state().horizon < 60:
                self._step('LookDown')
                found = self.masks.mask(st.object_type, det.object_id or '')
            if found is None:
                self._note(f'approach {st.object_type}: lost from view after {moves} move(s)')
                return False
            det = found
            estimate.moved(actions, int(det.mask.sum()))
            if blocked or estimate.within_reach():
                if not blocked:
                    why = f'estimated {estimate.distance_m():.2f} m away'
                break
        out = self._step(st.action, det.mask)
        self._note(f'approach {st.object_type} ({moves} move(s), {why}): {st} '
                   + ('succeeded' if out.success else f'failed: {out.message}'))
        return out.success

    def _approach_move(self, actions: tuple[str, ...]) -> bool:
        """One approach step; True when its MoveAhead was blocked (a sidestep turns back)."""
        for k, action in enumerate(actions):
            out = self._step(action)
            if out.success:
                continue
            if action == 'MoveAhead' and k > 0:  # facing sideways: face the object again
                self._run_actions(actions[k + 1:])
            return True
        return False

    def _renavigate(self, step: InteractionStep, ctx: InteractionContext) -> bool:
        """ORACLE (expert navigation only): the expert's route from the current state to where
        ``step`` can be done; True if it moved the agent there.

        The expert's navigation service leads to the pose of a navigation subgoal's *next*
        subgoal's first action, judged in the current state: taking an object again (after
        heating, cooling, cleaning it) is the first action of the PickupObject subgoal of that
        instance, so the route of the navigation before that subgoal is asked for; any other
        action asks for the route of the last navigation subgoal.
        """
        if (self.config.navigation != 'expert' or not self.config.expert_renavigation
                or self._nav.index < 0):
            return False
        object_id = step.object_id or (ctx.held_id if step.reacquire else '')
        route = self.robot.expert_route_to_action(step.action, object_id, step.object_type)
        if route.success and route.actions:
            failed = self._run_actions(route.actions)
            self._note(f'ORACLE expert route to {step.action} {object_id or step.object_type}: '
                       f'{len(route.actions)} actions'
                       + (f', {failed.message}' if failed is not None else ''))
            return failed is None
        index = self._navigation_before_pickup(step) if step.action == 'PickupObject' else None
        index = self._nav.index if index is None else index
        route = self.robot.expert_navigation(index, 0, False, self._expert_seed(index))
        if not route.success or not route.actions:
            self._note('ORACLE expert re-navigation: '
                       + (route.message if not route.success else 'already there'))
            return False
        failed = self._run_actions(route.actions)
        self._note(f'ORACLE expert re-navigation (subgoal {index}): {len(route.actions)} actions'
                   + (f', {failed.message}' if failed is not None else ''))
        return failed is None

    def _navigation_before_pickup(self, step: InteractionStep) -> int | None:
        """The navigation subgoal right before the PickupObject subgoal of ``step``'s
        instance (the latest one), or None."""
        if not step.object_id:
            return None
        found = None
        for before, after in itertools.pairwise(self._subgoals):
            if (before.is_navigation and after.type == 'PickupObject'
                    and after.object_ids[:1] == (step.object_id,)):
                found = before.index
        return found
