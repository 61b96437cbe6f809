"""The exploration node's modules import nothing of the simulator (only the offline tools in
amslam_learning.exploration do; tests/test_import_rules.py checks every module's imports)."""

from __future__ import annotations

import subprocess
import sys

import pytest

RUNTIME = ('amslam_exploration.policy', 'amslam_exploration.phase', 'amslam_exploration.driver',
           'amslam_exploration.semantic_search', 'amslam_exploration.combined',
           'amslam_exploration.subgoals', 'amslam_exploration.multimodal.policy',
           'amslam_exploration.random_exploration')


@pytest.mark.slow
def test_runtime_modules_do_not_import_the_simulator() -> None:
    code = ('import sys\n' + ''.join(f'import {m}\n' for m in RUNTIME)
            + "print(sorted(m for m in sys.modules if m.startswith('amslam_sim')))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=300)
    assert out.stdout.strip() == '[]'
