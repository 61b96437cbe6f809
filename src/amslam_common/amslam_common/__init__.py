"""amslam_common: the ROS glue every amslam node shares.

- :mod:`amslam_common.dds`: the loopback-only Fast DDS profile and how to opt out.
- :mod:`amslam_common.conversions`: numpy arrays <-> sensor_msgs/Image.
- :mod:`amslam_common.calls`: fast blocking service calls on a spun executor.
"""
