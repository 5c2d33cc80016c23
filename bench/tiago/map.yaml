# Column map of the tiago-mocap CSV files for `calib measure --driver csv --map`.
time: t_start_robot
markers:
  p1: [x1, y1, z1]
  p2: [x2, y2, z2]
  p3: [x3, y3, z3]
  p4: [x4, y4, z4]
std: {column: marker_std_mm, scale: 0.001}
