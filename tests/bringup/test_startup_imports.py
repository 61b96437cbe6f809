"""Graph start-up cost: the nodes of an oracle graph start without importing torch.

Importing torch costs about 2 s of CPU per process. With two graphs side by side on two cores
(``orchestrate.py eval --workers 2``), four nodes paying it made each worker's start-up CPU-bound.
Only the learned parts (the local-map CNN, the segmenter, the multimodal policy, the parsers)
need torch, and they import it when they are configured.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

_CONSTRUCT = """
import sys
import rclpy
from amslam_exploration.exploration_node import ExplorationNode
from amslam_interaction.execution_node import ExecutionNode
from amslam_mapping.mapping_node import MappingNode
from amslam_planning.planner_node import PlannerNode
from amslam_sim.sim_node import SimNode
assert 'torch' not in sys.modules, 'a node module imports torch'
rclpy.init()
for cls in (SimNode, MappingNode, PlannerNode, ExplorationNode, ExecutionNode):
    node = cls()
    loaded = 'torch' in sys.modules
    node.destroy_node()
    assert not loaded, f'{cls.__name__} imports torch with its default (oracle) parameters'
rclpy.shutdown()
print('no torch')
"""


@pytest.mark.slow
def test_the_oracle_graph_nodes_start_without_torch() -> None:
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', '91'))
    run = subprocess.run([sys.executable, '-c', _CONSTRUCT], capture_output=True, text=True,
                         timeout=120, env=env)
    assert run.returncode == 0, run.stderr[-2000:]
    assert 'no torch' in run.stdout


def test_the_integer_map_paths_do_not_need_torch() -> None:
    """The semantic map, the explored area and the integer spatial transform run without torch
    in the interpreter (checked in a child, as this test process may hold torch already)."""
    code = ("import sys\n"
            "from amslam_mapping.explored_area import explored_from_poses\n"
            "from amslam_mapping.neural_slam import SemanticMap\n"
            "area = explored_from_poses([(18, 18, 0), (17, 18, 0)])\n"
            "assert area.allocentric().sum() > 0\n"
            "assert area.egocentric().shape == (37, 37)\n"
            "SemanticMap()\n"
            "assert 'torch' not in sys.modules\n")
    run = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr[-2000:]
