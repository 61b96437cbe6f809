"""``python -m amslam_sim.tools.expert``: JSON with solved / total on stdout, a progress bar on
stderr."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_expert_cli_runs_the_expert_from_the_start_state() -> None:
    for mode in ('replan', 'replay'):
        out = subprocess.run([sys.executable, '-m', 'amslam_sim.tools.expert', '--split',
                              'test_unseen', '--tasks', '3', '--mode', mode],
                             capture_output=True, text=True, check=True, timeout=300)
        result = json.loads(out.stdout)
        assert result['total'] == 3 and result['solved'] == 3, result
        assert result['same_actions_as_recorded'] == 3
        assert sum(v['total'] for v in result['per_type'].values()) == 3
        assert 'expert test_unseen' in out.stderr and '3/3' in out.stderr
        assert result['sampling']['tasks_generated'] == 3
