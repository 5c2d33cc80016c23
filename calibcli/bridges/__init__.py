"""Bridge processes for `calib measure --driver exec`: they speak calib's JSON-lines protocol.

`sim_bridge` is the reference bridge (the simulated robot of `--driver sim`); `ros2_moveit_bridge`
is an example for a ROS 2 / MoveIt robot (needs a ROS 2 installation; not imported by calib).
The protocol is described in docs/measure.md.
"""
