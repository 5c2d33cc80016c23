# Example cell: a Franka Research 3 driven through franky (calibcli/bridges/franky_bridge.py), on a
# table with a wall behind it and a camera pole carrying the tracker: the Panda cell's layout (same
# reach, 0.855 m). SI units (m, rad). All poses are in fr3_link0's frame (z up; the FR3 faces +x).
# `calib measure RUN --driver exec` runs the franky bridge configured under measure: below.
name: fr3-cell
robot:
  urdf: fr3.urdf          # relative to this file
  base_link: fr3_link0
  tool_link: fr3_link8    # the flange
joints:                   # the FR3 datasheet's limits less 0.05 rad, so that no pose commands a joint at its limit
  fr3_joint1: {lower: -2.6937, upper: 2.6937}
  fr3_joint2: {lower: -1.7337, upper: 1.7337}
  fr3_joint3: {lower: -2.8507, upper: 2.8507}
  fr3_joint4: {lower: -2.9921, upper: -0.2018}
  fr3_joint5: {lower: -2.7565, upper: 2.7565}
  fr3_joint6: {lower: 0.5945, upper: 4.4669}
  fr3_joint7: {lower: -2.9659, upper: 2.9659}
markers:                  # metres, in tool_link's frame (flange frame, z out of the flange)
  # the example cells' asymmetric 7-marker tool (21 pairwise distances 55..144 mm, not coplanar)
  m1: [0.058, -0.013, 0.032]
  m2: [-0.028, -0.019, 0.079]
  m3: [0.060, 0.049, 0.122]
  m4: [0.060, -0.002, 0.100]
  m5: [0.002, 0.079, 0.063]
  m6: [-0.004, -0.048, 0.131]
  m7: [-0.058, 0.037, 0.045]
tool:                     # the measurement tool as payload, for gravity (compliance)
  mass: 0.73              # kg (a Franka Hand carrying the marker tool)
  com: [-0.01, 0.0, 0.03] # m in tool_link frame
obstacles:                # poses in base_link frame; xyz m, rpy rad
  # table: top face at z = -0.005 (5 mm below the base), 0.8 m high, x from the wall at -0.45 to 0.95
  - {name: table, shape: box, size: [1.4, 1.2, 0.8], pose: {xyz: [0.25, 0.0, -0.405], rpy: [0, 0, 0]}}
  # wall 0.45 m behind the robot (front face at x = -0.45), from the floor (z = -0.805) up to 2.2 m
  - {name: wall, shape: box, size: [0.1, 3.0, 3.0], pose: {xyz: [-0.5, 0.0, 0.695], rpy: [0, 0, 0]}}
  # camera pole (tracker mount) 0.74 m from the base axis, from the floor up to z = 1.395
  - {name: camera_pole, shape: cylinder, radius: 0.04, length: 2.2, pose: {xyz: [0.55, -0.5, 0.295], rpy: [0, 0, 0]}}
sampling:
  per_joint: 5
  margin: 0.01            # m safety margin for collision checks
workspace:                # optional restriction of the tool position (base_link frame); generous
  box: {min: [-0.45, -1.0, 0.0], max: [1.0, 1.0, 1.3]}
tracker:
  noise: 1.0e-4           # m, std per axis
  # on top of the camera pole, 1.6 m from the base origin, its z axis aimed at (0.35, 0.0, 0.35)
  pose: {xyz: [0.55, -0.5, 1.45], rpy: [2.6863, 0.0, -2.7611]}   # in base_link frame (simulators only)
gravity: [0.0, 0.0, -9.81] # m/s^2 in base_link frame
measure:
  exec:
    command: "{python} -m calibcli.bridges.franky_bridge {run}"
    timeout: 60           # [s] per motion and read
    settle_timeout: 10    # [s]
  motion:                 # what `calib select`'s expected duration assumes; the franky bridge gives it to franky
    speed_factor: 0.2     # franky's relative dynamics factor: velocity, acceleration and jerk limits x 0.2
    settle_time: 1.0      # [s] per pose, from arrival until the bridge finds the arm still
    average_time: 0.3     # [s] per pose: joint_window + the tracker's window
    velocity: {fr3_joint1: 2.175, fr3_joint2: 2.175, fr3_joint3: 2.175, fr3_joint4: 2.175, fr3_joint5: 2.61,
               fr3_joint6: 2.61, fr3_joint7: 2.61}       # [rad/s] franky's joint velocity maxima
    acceleration: {fr3_joint1: 15, fr3_joint2: 7.5, fr3_joint3: 10, fr3_joint4: 12.5, fr3_joint5: 15,
                   fr3_joint6: 20, fr3_joint7: 20}       # [rad/s^2] franky's joint acceleration maxima
  franky:                 # the bridge's settings (docs/measure.md, "Franka arms through franky")
    host: 172.16.0.2      # the arm's FCI address (franky-sim: the address it prints; or --host)
    still_tolerance: 1.0e-4 # [rad] settled when every joint stays within this band (peak to peak) ...
    still_time: 0.3       # [s] ... for this long
    joint_window: 0.1     # [s] read_joints averages the robot state over this
    tracker:              # where the markers come from (a real cell: source: ros and the tracker's topics,
      #                     e.g. markers: {m1: /tracker/m1, ...}; see docs/measure.md)
      source: franky-sim  # the simulated cell's mocap (python -m calibcli.bridges.franky_sim_cell)
      window: 0.2         # [s] averaged per pose
      rate: 100           # [Hz]
      min_samples: 5      # a marker seen fewer times is blank
