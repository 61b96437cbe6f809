"""FrameSync: which frames mapping_node maps, in which order, and which mark the explored area."""

from __future__ import annotations

from dataclasses import dataclass

from amslam_common.map_frame import MapPose
from amslam_mapping.frame_sync import FrameSync

TABLE = {1: ('Fridge|1', 'Fridge')}


@dataclass
class State:
    step_count: int
    command_seq: int = 0
    last_action: str = ''
    x: float = 1.0
    y: float = 2.0
    rotation: int = 0


def frame(sync: FrameSync, stamp: int, state: State) -> None:
    for stream in sync.streams:
        sync.add(stream, stamp, state if stream == 'state' else f'{stream}@{stamp}')


def oracle_sync() -> FrameSync:
    return FrameSync(('rgb', 'state', 'depth', 'ids'), needs_tables=True)


def test_the_first_frame_starts_the_map_and_marks_the_explored_area() -> None:
    sync = oracle_sync()
    sync.add_table(10, TABLE)
    frame(sync, 10, State(0))
    (out,) = sync.release()
    assert out.new_episode and not out.unannounced and out.marks_explored and not out.skip
    assert out.pose == MapPose(18, 18, 0) and out.table == TABLE and out.table_changed
    assert out.items['rgb'] == 'rgb@10'


def test_a_frame_waits_for_its_table_and_for_the_command_it_answers() -> None:
    sync = oracle_sync()
    frame(sync, 10, State(0))
    assert sync.release() == []  # no table of this episode yet
    sync.add_table(10, TABLE)
    assert [f.stamp for f in sync.release()] == [10]
    frame(sync, 20, State(1, command_seq=1, last_action='MoveAhead', y=2.25))
    sync.add_table(20, TABLE)
    assert sync.release() == []  # overtook exploration command 1
    sync.add_command(1, 'MoveAhead', injected=False)
    (out,) = sync.release()
    assert out.marks_explored and not out.table_changed and out.pose == MapPose(17, 18, 0)


def test_injected_and_repeated_commands_do_not_mark_the_explored_area() -> None:
    sync = FrameSync(('rgb', 'state'), needs_tables=False)
    sync.add_command(1, 'RotateRight', injected=True)
    sync.add_command(2, 'MoveAhead', injected=False)
    frame(sync, 1, State(0))
    frame(sync, 2, State(1, command_seq=1, last_action='RotateRight'))
    frame(sync, 3, State(2, command_seq=2, last_action='MoveAhead'))
    frame(sync, 4, State(3, command_seq=2, last_action='LookDown'))  # a /sim/step frame
    marks = [f.marks_explored for f in sync.release()]
    assert marks == [True, False, True, False]


def test_frames_before_an_episode_start_are_skipped() -> None:
    sync = FrameSync(('rgb', 'state'), needs_tables=False)
    frame(sync, 5, State(7))
    (out,) = sync.release()
    assert out.skip.startswith('frames before the first agent state') and out.pose is None


def test_a_frame_whose_table_never_comes_is_given_up_behind_ten_others() -> None:
    sync = oracle_sync()
    for stamp in range(1, 12):
        frame(sync, stamp, State(0 if stamp == 1 else stamp - 1))
    (out,) = sync.release()
    assert out.stamp == 1 and 'no instance table' in out.skip


def test_a_new_episode_without_reset_is_flagged_and_reset_forgets_the_episode() -> None:
    sync = FrameSync(('rgb', 'state'), needs_tables=False)
    frame(sync, 1, State(0))
    frame(sync, 2, State(1))
    frame(sync, 3, State(0, x=5.0))
    out = sync.release()
    assert [f.new_episode for f in out] == [True, False, True]
    assert out[2].unannounced and out[2].pose == MapPose(18, 18, 0)
    sync.reset()
    frame(sync, 4, State(0))
    (again,) = sync.release()
    assert again.new_episode and not again.unannounced


def test_the_state_stream_is_required() -> None:
    import pytest

    with pytest.raises(ValueError, match='state'):
        FrameSync(('rgb',), needs_tables=False)


def test_the_commands_kept_do_not_grow_over_episodes() -> None:
    sync = FrameSync(('rgb', 'state'), needs_tables=False)
    stamp, seq = 0, 0
    for _ in range(5):  # five episodes of 40 commanded steps each, one graph, no reset
        stamp += 1
        frame(sync, stamp, State(0, command_seq=seq))
        for step in range(1, 41):
            seq, stamp = seq + 1, stamp + 1
            sync.add_command(seq, 'MoveAhead', injected=step % 3 == 0)
            frame(sync, stamp, State(step, command_seq=seq, last_action='MoveAhead'))
        marks = [f.marks_explored for f in sync.release()]
        assert len(marks) == 41 and sum(marks) == 1 + 40 - 13
        assert len(sync._commands) == 0
