"""control_msgs for calib's ROS 1 tests (Debian packages none): see msg/__init__.py."""
