"""What actions do: interaction semantics, placement, shortest paths, interaction poses,
reachability."""
