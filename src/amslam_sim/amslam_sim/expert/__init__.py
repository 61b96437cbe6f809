"""The expert: demonstrations of a task's plan and the oracle navigation to a subgoal."""
