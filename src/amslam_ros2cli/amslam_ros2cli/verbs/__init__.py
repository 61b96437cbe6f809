"""The ros2 command's verbs, one module each."""
