# The affordance-aware semantic occupancy grid: one confidence layer per class.
# Layer c of cell (row, col) is confidences[c * info.height * info.width + row * info.width + col];
# row 0 is the top of the map as the paper draws it (the start pose faces up).
std_msgs/Header header
nav_msgs/MapMetaData info
string[] class_names            # the N_large object classes, then "Navigable"
float32[] confidences           # [C, H, W] row-major, in [0, 1]
