"""The object interaction transformer (paper: "Object Interaction Transformer" and the Validation
appendix): an interaction subgoal's instruction, the frames seen during it and its past actions ->
the next interaction action (or the subgoal's end) and the type of the object to act on.

``python -m amslam_interaction.interaction_transformer dataset|train|eval|sample``;
docs/interaction_transformer.md.
"""
