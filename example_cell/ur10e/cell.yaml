# Example cell: a UR10e on a table, with a wall behind it and a camera pole carrying the tracker.
# SI units (m, rad). All poses are in base_link's frame (= UR's DH base frame, z up).
name: ur10e-cell
robot:
  urdf: ur10e.urdf        # relative to this file
  base_link: base_link
  tool_link: flange
joints:                   # all six are calibrated; ranges narrowed for sampling: the URDF's +-2 pi
  # limits repeat every angle twice, and a 5-value grid over them holds only 2 distinct angles
  shoulder_pan_joint: {lower: -2.8, upper: 2.8}
  shoulder_lift_joint: {lower: -3.0, upper: 0.0}   # upper arm above the table
  elbow_joint: {lower: -2.8, upper: 2.8}
  wrist_1_joint: {lower: -2.8, upper: 2.8}
  wrist_2_joint: {lower: -2.8, upper: 2.8}
  wrist_3_joint: {lower: -2.8, upper: 2.8}
markers:                  # metres, in tool_link's frame (flange frame, z out of the flange)
  # asymmetric 7-marker tool: 21 pairwise distances 55..144 mm, all different by >= 2.5 mm; not coplanar
  m1: [0.058, -0.013, 0.032]
  m2: [-0.028, -0.019, 0.079]
  m3: [0.060, 0.049, 0.122]
  m4: [0.060, -0.002, 0.100]
  m5: [0.002, 0.079, 0.063]
  m6: [-0.004, -0.048, 0.131]
  m7: [-0.058, 0.037, 0.045]
tool:                     # the measurement tool as payload, for gravity (compliance)
  mass: 0.6               # kg
  com: [0.0, 0.0, 0.05]   # m in tool_link frame
obstacles:                # poses in base_link frame; xyz m, rpy rad
  # table: top face at z = -0.005 (5 mm below the base), 0.8 m high, x from -1.1 to the wall at +0.9
  - {name: table, shape: box, size: [2.0, 1.6, 0.8], pose: {xyz: [-0.1, 0.0, -0.405], rpy: [0, 0, 0]}}
  # wall 0.9 m behind the robot (front face at x = +0.9), from the floor (z = -0.805) up to 2.2 m
  - {name: wall, shape: box, size: [0.1, 4.0, 3.0], pose: {xyz: [0.95, 0.0, 0.695], rpy: [0, 0, 0]}}
  # camera pole (tracker mount) 1.2 m from the base axis, from the floor up to z = 1.595
  - {name: camera_pole, shape: cylinder, radius: 0.04, length: 2.4, pose: {xyz: [-0.85, -0.85, 0.395], rpy: [0, 0, 0]}}
sampling:
  per_joint: 5
  margin: 0.01            # m safety margin for collision checks
workspace:                # optional restriction of the tool position (base_link frame); generous
  box: {min: [-1.5, -1.5, 0.0], max: [0.9, 1.5, 1.6]}
tracker:
  noise: 1.0e-4           # m, std per axis
  # on top of the camera pole, 2.0 m from the base origin, its z axis aimed at (-0.45, 0.1, 0.4)
  pose: {xyz: [-0.85, -0.85, 1.65], rpy: [2.452, 0.0, 2.7431]}   # in base_link frame (simulator only)
gravity: [0.0, 0.0, -9.81] # m/s^2 in base_link frame
