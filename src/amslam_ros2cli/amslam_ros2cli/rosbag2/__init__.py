"""rosbag2 bags in MCAP storage: QoS and metadata text, message definitions, writer, reader.

The layout is rosbag2's: a folder with ``<folder name>_0.mcap`` (profile ``ros2``, schemas
``ros2msg``, messages ``cdr``, each channel's ``offered_qos_profiles`` and ``topic_type_hash``
in its metadata) and a ``metadata.yaml`` (``rosbag2_bagfile_information``, version 9, Jazzy).
Nothing here needs rclpy except :mod:`recording` (the subscriptions) and the two rclpy
conversions of :mod:`qos`.
"""
