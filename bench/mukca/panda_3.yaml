# MUKCa recordings of panda_3 (../shared/datasets/mukca/data/panda_3): a ball on the flange put into the two
# sockets (50 mm apart) of a printed tool placed at several tool positions; nothing else measured.
name: mukca-panda_3
robot:
  urdf: ../../../shared/datasets/mukca/urdf/panda.urdf
  base_link: panda_link0
  tool_link: ball_link          # the ball centre: a nominal guess in the URDF
  dynamics: franka_panda
markers:
  ball_centre: [0.0, 0.0, 0.0]  # the tool point, in ball_link (a marker named "ball" would clash with the URDF's ball_joint on export)
artefacts:
  sockets:                      # every tool position P gives points P/hole_0 and P/hole_1
    points: [hole_0, hole_1]
    distances:
      - {between: [hole_0, hole_1], length: 0.050, std: 5.0e-5}   # printed, checked with a caliper to better than 0.1 mm
