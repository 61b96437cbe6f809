"""The benchmark: the provider registry, goal conditions, metrics and subgoal plans."""
