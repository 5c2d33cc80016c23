# MUKCa recordings of dinova_1 (../shared/datasets/mukca/data/dinova_1): a ball on the flange put into the two
# sockets (50 mm apart) of a printed tool placed at several tool positions; nothing else measured.
name: mukca-dinova_1
robot:
  urdf: ../../../shared/datasets/mukca/urdf/gen3lite.urdf
  base_link: kinova_base_link
  tool_link: ball_link          # the ball centre: a nominal guess in the URDF
  dynamics: kinova_gen3_lite
markers:
  ball_centre: [0.0, 0.0, 0.0]  # the tool point, in ball_link (a marker named "ball" would clash with the URDF's ball_joint on export)
artefacts:
  sockets:                      # every tool position P gives points P/hole_0 and P/hole_1
    points: [hole_0, hole_1]
    distances:
      - {between: [hole_0, hole_1], length: 0.050, std: 5.0e-5}   # printed, checked with a caliper to better than 0.1 mm
joints:                         # this URDF limits joint_6 to +-2.09 rad; the recordings reach +-2.74
  joint_1:
  joint_2:
  joint_3:
  joint_4:
  joint_5:
  joint_6: {lower: -2.79, upper: 2.79}
