"""The simulator side of the learning pipeline: the commands that render datasets from the ALFRED
replica or run models in the simulator.

Model code (networks, training on rendered data, checkpoints, the policies the nodes load) lives
with its node's package and imports no simulator; this package holds what needs
:mod:`amslam_sim` to run, and no node imports it (``tests/test_import_rules.py``).

    python -m amslam_learning.exploration dataset|eval|areas|prior   # the exploration policy
    python -m amslam_learning.local_map eval|sample                  # the local-map CNN
"""
