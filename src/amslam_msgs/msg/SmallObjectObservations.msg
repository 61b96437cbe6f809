std_msgs/Header header
amslam_msgs/SmallObjectObservation[] observations
