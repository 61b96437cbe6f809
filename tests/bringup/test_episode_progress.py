"""The episode progress line: phase, steps, failures, subgoal, in place on a terminal."""

from __future__ import annotations

import io


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_line_says_phase_steps_failures_and_subgoal() -> None:
    from amslam_bringup.episode_progress import EpisodeProgressLine

    now = [0.0]
    out = Tty()
    line = EpisodeProgressLine('alfred_valid_seen/3', out, clock=lambda: now[0])
    line.phase('exploration')
    line.state(212, 3)
    now[0] = 41.2
    assert line.line() == 'episode alfred_valid_seen/3 [exploration] step 212 (3 failed)  41.2 s'
    line.subgoals_total = 7
    line.phase('execution')
    line.subgoal(2, 'PickupObject', 'Apple')
    assert 'subgoal 3/7 PickupObject Apple' in line.line()
    line.close()
    text = out.getvalue()
    assert text.count('\r') >= 2 and text.endswith('\n') and '\x1b[K' in text


def test_in_a_log_it_writes_a_line_only_when_something_changed() -> None:
    from amslam_bringup.episode_progress import EpisodeProgressLine

    now = [0.0]
    out = io.StringIO()
    line = EpisodeProgressLine('valid_unseen/0', out, clock=lambda: now[0])
    line.phase('exploration')
    for t in range(1, 40):
        now[0] = float(t)
        line.draw()  # nothing new but the time
    line.state(5, 0)
    now[0] = 50.0
    line.draw()
    lines = out.getvalue().splitlines()
    assert lines == ['episode valid_unseen/0 [exploration] step 0  0.0 s',
                     'episode valid_unseen/0 [exploration] step 5  50.0 s']
