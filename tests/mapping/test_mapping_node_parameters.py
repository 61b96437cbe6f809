"""A mapping_node started with a parameter it does not have, or a value it does not take, stops
at once with a message naming the parameter and what is allowed (an ablation with a typo must
not silently run the baseline)."""

from __future__ import annotations

import subprocess

import pytest

from tests.support.processes import REPO, ROS2

pytestmark = pytest.mark.graph


@pytest.mark.parametrize(('override', 'expected'), [
    ('local_predictr:=neural', "mapping_node has no parameter 'local_predictr' (its parameters: "
                               'detector, detector_checkpoint, detector_sighting_query, '
                               'local_predictor, local_predictor_checkpoint,'),
    ('local_predictor:=bogus', "parameter 'local_predictor' is 'bogus', not one of: neural, "
                               'oracle'),
])
def test_a_bad_parameter_stops_the_node_naming_it(override: str, expected: str) -> None:
    done = subprocess.run([ROS2, 'run', 'amslam_mapping', 'mapping_node', '--ros-args', '-p',
                           override], capture_output=True, text=True, timeout=60, cwd=REPO)
    assert done.returncode == 2, done.stdout + done.stderr
    assert expected in done.stderr, done.stderr
