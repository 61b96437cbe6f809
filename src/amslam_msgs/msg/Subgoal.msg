# One subgoal of a task (ALFRED's high-level PDDL actions).
int32 index
string type                     # GotoLocation, PickupObject, PutObject, CoolObject, HeatObject,
                                # CleanObject, SliceObject or ToggleObject
string target                   # object type the subgoal goes to or acts on, for example Apple
string container                # the receptacle the target stands in (navigation), or empty
string receptacle               # PutObject: where the held object goes; empty otherwise
string[] object_ids             # oracle only: the instances the expert planned (target first)
string instruction              # the step-by-step instruction for this subgoal
string source                   # oracle (ground truth) or parser (learned)
