# The explored-area map (paper: 1 where the agent has observed, 0 elsewhere, 2 at the agent).
std_msgs/Header header
nav_msgs/MapMetaData info
uint8[] cells                   # [H, W] row-major, allocentric (map frame)
int32 agent_row
int32 agent_col
int32 agent_rotation            # map-frame rotation, degrees
