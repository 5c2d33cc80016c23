"""Bridge processes for `calib measure --driver exec` / `--driver ros`: they speak calib's JSON-lines protocol.

`sim_bridge` is the reference bridge (the simulated robot of `--driver sim`). `ros1_bridge` and
`ros2_moveit_bridge` are the ROS bridges `--driver ros` starts (run as scripts under ROS's Python;
their ROS-independent logic is `ros_core` and `ros_tracker`); `ros1_sim` is a simulated ROS 1
cell (arm and mocap nodes) for rehearsals and tests. The protocol is described in docs/measure.md.
"""
