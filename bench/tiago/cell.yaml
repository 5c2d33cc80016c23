# PAL TIAGo arm observed by Qualisys motion capture (../shared/datasets/tiago-mocap).
# Four points of one rigid body fixed to the hand; their positions are unknown (estimated).
name: tiago-mocap
robot:
  urdf: ../../../shared/datasets/tiago-mocap/tiago_48_schunk.urdf
  base_link: base_footprint
  tool_link: wrist_ft_tool_link
markers:
  p1: unknown
  p2: unknown
  p3: unknown
  p4: unknown
tracker:
  noise: 2.0e-4
