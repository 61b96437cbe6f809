# One task of the benchmark: what the agent is told, and where it runs.
string task_id
string task_type                # one of ALFRED's 7 task types
string goal_text                # the high-level goal description
string[] instructions           # one step-by-step instruction per subgoal

string scene_id
string split
int32 index
int64 seed
int32 expert_steps              # L*: the expert's number of low-level actions (for PLW metrics)
