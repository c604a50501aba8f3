"""The robot skill interface: what agents may ask of a robot, shaped like ROS 2 actions."""
