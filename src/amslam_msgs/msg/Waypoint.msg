# A pose from which the agent can interact with an object (the paper's waypoint).
int32 row                       # map cell (37 x 37 grid, start pose at the centre facing up)
int32 col
int32 rotation                  # map-frame rotation, degrees clockwise from up
int32 horizon                   # degrees; HORIZON_UNKNOWN until the horizon search decides it
int32 HORIZON_UNKNOWN = -1000
string source                   # object_map, instance_mask or container
string reason                   # why this waypoint was chosen, in words
