# One exploration action for the simulated robot, published by the exploration node.
std_msgs/Header header
uint64 seq                      # strictly increasing within an episode; answered in AgentState.command_seq
string action                   # MoveAhead, RotateLeft, RotateRight, LookUp, LookDown or Stop
bool injected                   # true for actions added by the augmentation (RotateRight, zigzag)
string policy                   # which exploration policy chose it
