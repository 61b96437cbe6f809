"""The multimodal exploration transformer (paper, "The exploration module" and its appendix).

``features``: the action vocabulary and the input encodings shared by training and inference;
``model``: the network; ``checkpoint``: saving and loading with the sidecar; ``policy``: the
:class:`~amslam_exploration.policy.ExplorationPolicy` of ``policy: multimodal``. Nothing here
imports the simulator (the offline tools are in :mod:`amslam_exploration.learning`).
"""
