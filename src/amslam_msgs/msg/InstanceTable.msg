# Ground truth (oracle only): which object each instance id of /sim/gt/instance_ids shows.
std_msgs/Header header
int32[] ids
string[] object_ids
string[] object_types
