"""Which frames mapping_node maps, when, and how: the frame synchronisation core (no ROS).

Per simulator step the mapping node receives several topics with the step's stamp: the camera
image, the agent state and, for the ORACLE predictor and detector, ground-truth depth and
instance ids, plus the latched instance table and the exploration commands. Topics are not
ordered among each other. :class:`FrameSync` collects them and releases each step, in stamp
order, once it can be mapped, with every decision the node needs made here:

- a frame waits (at most ``max_wait_frames`` frames behind it) for its instance table (the first
  frame of an episode: a table of this episode; once the simulator is seen to publish one per
  step: the table of its own stamp or a later one) and, when it answers an exploration command,
  for that command (the frame may overtake the command);
- the map's start pose is the first agent state with ``step_count == 0`` after :meth:`reset`
  (or start-up); a later step-0 state starts a new map; frames before any start are skipped;
- the explored area is marked at the episode's first frame and at frames produced by the
  exploration policy's own actions (commands with ``injected`` false: the paper masks injected
  steps); /sim/step frames carry the last command's seq again, so only the first frame with a
  seq, and only if it did that command's action, answers it.

The agent state needs the fields of ``amslam_msgs/AgentState`` used here: ``x``, ``y``,
``rotation``, ``step_count``, ``command_seq``, ``last_action``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from amslam_common.episode_start import EpisodeStart
from amslam_common.map_frame import MapPose, WorldPose

from .stamp_grouping import StampedHistory, StampGroup, StampGrouper

STATE = 'state'
NO_START = ('frames before the first agent state with step_count 0 are skipped (waiting for an '
            'episode start)')
MAX_WAIT_FRAMES = 10
TABLES_KEPT = 64
IdTable = dict[int, tuple[str, str]]


@dataclass(frozen=True)
class ReleasedFrame:
    """One step, ready to map (or to skip, when ``skip`` says why).

    Attributes:
        stamp: the step's stamp (ns).
        items: the step's messages by stream name (``state``, ``rgb``, ...).
        new_episode: this frame starts a new map (clear the map first).
        unannounced: the new episode came without :meth:`FrameSync.reset` (worth a warning).
        pose: the agent's map pose (None when skipped before any episode start).
        table: the instance table of the step when tables are used (None otherwise).
        table_changed: ``table`` differs from the last released one (predictors memoise it).
        marks_explored: mark the explored area at ``pose`` (else only move the agent marker).
        skip: empty, or why the frame is not mapped.
    """

    stamp: int
    items: dict[str, Any]
    new_episode: bool = False
    unannounced: bool = False
    pose: MapPose | None = None
    table: IdTable | None = None
    table_changed: bool = False
    marks_explored: bool = False
    skip: str = ''


class FrameSync:
    """Collects the streams of each step and releases steps in order (see the module docstring).

    Args:
        streams: the per-step streams a frame needs (``state`` among them).
        needs_tables: frames wait for the latched instance table (the oracles need it).
        max_wait_frames: complete frames allowed to queue behind one that waits.
    """

    def __init__(self, streams: Iterable[str], needs_tables: bool,
                 max_wait_frames: int = MAX_WAIT_FRAMES) -> None:
        self.streams = tuple(streams)
        if STATE not in self.streams:
            raise ValueError(f"the streams must include '{STATE}', got {self.streams}")
        self.needs_tables = needs_tables
        self.max_wait_frames = max_wait_frames
        self.grouper = StampGrouper(self.streams)
        self.tables = StampedHistory(keep=TABLES_KEPT)
        self.episode = EpisodeStart()
        self._waiting: list[StampGroup] = []
        self._tables_per_step = False
        self._table: IdTable | None = None
        self._start_key = -1
        self._commands: dict[int, tuple[str, bool]] = {}
        self._seq_used: set[int] = set()

    # -- input ----------------------------------------------------------------------------------
    def add(self, stream: str, stamp: int, msg: Any) -> list[int]:
        """One message of a per-step stream; returns the stamps of frames given up as never
        complete (a stream that is not published, e.g. ground truth switched off)."""
        result = self.grouper.add(stream, stamp, msg)
        self._waiting.extend(result.ready)
        return result.dropped

    def add_table(self, stamp: int, table: IdTable) -> None:
        """The latched instance table published with the step ``stamp``."""
        self.tables.add(stamp, table)

    def add_command(self, seq: int, action: str, injected: bool) -> None:
        """An exploration command (``injected``: an augmentation step, not the policy's)."""
        self._commands[int(seq)] = (action, not injected)

    def reset(self) -> None:
        """Forget the episode: the next agent state with step_count 0 starts the map."""
        self.grouper.clear()
        self._waiting.clear()
        self.episode.reset()
        self._commands.clear()
        self._seq_used.clear()

    # -- output ---------------------------------------------------------------------------------
    def release(self) -> list[ReleasedFrame]:
        """The frames that can be handled now, in stamp order (decided one after the other)."""
        out: list[ReleasedFrame] = []
        while self._waiting:
            group = self._waiting[0]
            ready = self._table_ready(group) and self._command_ready(group)
            if not ready and len(self._waiting) <= self.max_wait_frames:
                break
            self._waiting.pop(0)
            out.append(self._decide(group))
        return out

    def _table_ready(self, group: StampGroup) -> bool:
        if not self.needs_tables:
            return True
        state = group.items[STATE]
        if self.episode.starts_episode(int(state.step_count)):
            return self.tables.latest(group.stamp, self._start_key) is not None
        if self._tables_per_step and self.tables.newest_stamp() < group.stamp:
            return False  # its own table is still on its way
        return self.tables.latest(group.stamp) is not None

    def _command_ready(self, group: StampGroup) -> bool:
        seq = int(group.items[STATE].command_seq)
        return seq <= 0 or seq in self._seq_used or seq in self._commands

    def _decide(self, group: StampGroup) -> ReleasedFrame:
        state = group.items[STATE]
        world = WorldPose(float(state.x), float(state.y), int(state.rotation))
        had_start = self.episode.start is not None
        new_episode = self.episode.update(int(state.step_count), world)
        if new_episode:  # the commands of earlier episodes are never asked for again
            self._seq_used.clear()
            first = int(state.command_seq)
            self._commands = {s: c for s, c in self._commands.items() if s >= first}
            self._start_key = group.stamp
        frame = ReleasedFrame(group.stamp, group.items, new_episode, new_episode and had_start)
        if self.episode.start is None:
            return _with(frame, skip=NO_START)
        table, changed = None, False
        if self.needs_tables:
            table = self.tables.latest(group.stamp)
            if self.tables.latest(group.stamp, group.stamp - 1) is not None:
                self._tables_per_step = True
            if table is None:
                return _with(frame, skip='no instance table received yet (/sim/gt/instance_table)')
            changed = table != self._table
            self._table = table
        return _with(frame, pose=self.episode.to_map(world), table=table, table_changed=changed,
                     marks_explored=self._marks_explored(state))

    def _marks_explored(self, state: Any) -> bool:
        if int(state.step_count) == 0:
            return True
        seq = int(state.command_seq)
        if seq <= 0 or seq in self._seq_used:
            return False
        self._seq_used.add(seq)
        action, by_policy = self._commands.pop(seq, ('', False))
        return by_policy and action == state.last_action


def _with(frame: ReleasedFrame, **changes: Any) -> ReleasedFrame:
    from dataclasses import replace

    return replace(frame, **changes)
