# The simulated robot's state after a step (world frame: x east, y north, metres).
std_msgs/Header header

float64 x                       # metres
float64 y                       # metres
int32 rotation                  # degrees clockwise from north: 0, 90, 180 or 270
int32 horizon                   # degrees, positive looks down, in [-30, 60]
string held_object_type         # empty when the hand is free
string held_object_id           # ALFRED-style objectId, empty when the hand is free
int32 step_count                # steps taken this episode (failed ones included)
int32 failure_count             # failed actions this episode
bool episode_done               # step or failure limit reached

string last_action              # the action that produced this state
bool last_action_success
string last_message             # why it failed, or a short note
uint64 command_seq              # seq of the exploration command that produced it; 0 after a
                                # reset or a /sim/step call
