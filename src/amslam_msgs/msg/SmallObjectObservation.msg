# The best view of a small object class seen so far (largest confident mask).
string object_type
int32 row                       # map cell of the agent when it saw it
int32 col
int32 rotation                  # map-frame rotation, degrees
int32 horizon                   # degrees
int32 mask_area                 # pixels
float32 confidence
