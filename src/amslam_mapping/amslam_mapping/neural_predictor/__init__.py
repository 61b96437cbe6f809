"""The Neural SLAM local-map CNN (paper, appendix): 3 frames of one (x, y, r) -> the 21 x 10 x 7
egocentric patch, trained on the perception dataset (docs/neural_slam.md).

    python -m amslam_mapping.neural_predictor train [--device cpu|cuda] [--threads 1] ...
    python -m amslam_learning.local_map eval [--checkpoint PATH] ...     # in the simulator
    python -m amslam_learning.local_map sample [--checkpoint PATH]       # the sidecar's sample

``from_parameters`` is the factory that ``LOCAL_PREDICTORS`` registers lazily as ``neural``, so
torch is imported only when a node chooses it. Modules: ``model`` (the network), ``frames``
(resizing, horizon slots), ``predictor`` (the :class:`LocalPredictor`), ``checkpoint``,
``data`` (the dataset's pose groups), ``training``, ``metrics``, ``cli``. Nothing here imports
the simulator: the patch and aggregated-map figures and the fixed development sample, which
render frames, are :mod:`amslam_learning.local_map`.
"""

from __future__ import annotations

from typing import Any


def from_parameters(settings: Any) -> Any:
    """The ``neural`` local predictor of mapping_node's parameters (imports torch)."""
    from .predictor import from_parameters as build

    return build(settings)
