"""The local-map CNN in the simulator (the model, its data reader and training are
:mod:`amslam_mapping.neural_predictor`, which imports no simulator).

    python -m amslam_learning.local_map eval [--checkpoint PATH] ...   # patch and map figures
    python -m amslam_learning.local_map sample [--checkpoint PATH]     # the sidecar's fixed sample

Modules: ``evaluation`` (patch metrics, explorations in process, aggregated-map metrics, the
fixed development sample), ``cli``.
"""
