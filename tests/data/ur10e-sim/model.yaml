schema: calib/model
schema_version: 1
calib_version: 0.1.0
created: '2026-12-13T16:09:04+00:00'
inputs:
  cell: {path: ../../../example_cell/ur10e/cell.yaml, sha256: 64905bedcb72acabad83dc54a7e8547082179ea9d3f6c89ce14dfe102372a9eb}
  urdf: {path: ../../../example_cell/ur10e/ur10e.urdf, sha256: 1266ea6fda962b4419fc3f6c07581a372fd66993e85386f3c793fd5cb512f826}
cell: {name: ur10e-cell}
robot:
  base_link: base_link
  tool_link: flange
  chain: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint, flange_joint]
joints:
- {name: shoulder_pan_joint, type: revolute, lower: -2.8, upper: 2.8}
- {name: shoulder_lift_joint, type: revolute, lower: -3.0, upper: 0.0}
- {name: elbow_joint, type: revolute, lower: -2.8, upper: 2.8}
- {name: wrist_1_joint, type: revolute, lower: -2.8, upper: 2.8}
- {name: wrist_2_joint, type: revolute, lower: -2.8, upper: 2.8}
- {name: wrist_3_joint, type: revolute, lower: -2.8, upper: 2.8}
markers:
  m1: [0.058, -0.013, 0.032]
  m2: [-0.028, -0.019, 0.079]
  m3: [0.06, 0.049, 0.122]
  m4: [0.06, -0.002, 0.1]
  m5: [0.002, 0.079, 0.063]
  m6: [-0.004, -0.048, 0.131]
  m7: [-0.058, 0.037, 0.045]
identifiability:
  method: column-normalised QR, pivoting in priority order (base, markers, joints base-to-tip)
  configurations: 60
  seed: 0
  tolerance: 1.0e-06
  n_parameters: 69
  rank: 45
  identifiable: {base: 6, robot: 18, markers: 21}
  condition_number: 14.495828770353016
parameters:
- {name: base.tx, group: base, element: base, axis: tx, unit: m, nominal: 0.0, identifiable: true, pivot: 1.0}
- {name: base.ty, group: base, element: base, axis: ty, unit: m, nominal: 0.0, identifiable: true, pivot: 1.0}
- {name: base.tz, group: base, element: base, axis: tz, unit: m, nominal: 0.0, identifiable: true, pivot: 1.0}
- {name: base.rx, group: base, element: base, axis: rx, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.772641641318}
- {name: base.ry, group: base, element: base, axis: ry, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.764074123863}
- {name: base.rz, group: base, element: base, axis: rz, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.99735652308}
- name: shoulder_pan_joint.tx
  group: translations
  element: shoulder_pan_joint
  axis: tx
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.tx]
- name: shoulder_pan_joint.ty
  group: translations
  element: shoulder_pan_joint
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.ty]
- name: shoulder_pan_joint.tz
  group: translations
  element: shoulder_pan_joint
  axis: tz
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.tz]
- name: shoulder_pan_joint.rx
  group: rotations
  element: shoulder_pan_joint
  axis: rx
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.rx, base.ty]
- name: shoulder_pan_joint.ry
  group: rotations
  element: shoulder_pan_joint
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.ry, base.tx]
- name: shoulder_pan_joint.rz
  group: offsets
  element: shoulder_pan_joint
  axis: rz
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.rz]
- {name: shoulder_lift_joint.tx, group: translations, element: shoulder_lift_joint, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.862083324688}
- name: shoulder_lift_joint.ty
  group: translations
  element: shoulder_lift_joint
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.tz]
- {name: shoulder_lift_joint.tz, group: translations, element: shoulder_lift_joint, axis: tz, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.897123418014}
- {name: shoulder_lift_joint.rx, group: rotations, element: shoulder_lift_joint, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.699965836254}
- name: shoulder_lift_joint.ry
  group: rotations
  element: shoulder_lift_joint
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.rz]
- {name: shoulder_lift_joint.rz, group: offsets, element: shoulder_lift_joint, axis: rz, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.855438269502}
- {name: elbow_joint.tx, group: translations, element: elbow_joint, axis: tx, unit: m, nominal: 0.0, identifiable: true, pivot: 0.7117477768}
- {name: elbow_joint.ty, group: translations, element: elbow_joint, axis: ty, unit: m, nominal: 0.0, identifiable: true, pivot: 0.549171385121}
- name: elbow_joint.tz
  group: translations
  element: elbow_joint
  axis: tz
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [shoulder_lift_joint.tz]
- {name: elbow_joint.rx, group: rotations, element: elbow_joint, axis: rx, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.716248026951}
- {name: elbow_joint.ry, group: rotations, element: elbow_joint, axis: ry, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.670417986778}
- name: elbow_joint.rz
  group: offsets
  element: elbow_joint
  axis: rz
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [shoulder_lift_joint.rz, elbow_joint.ty]
- {name: wrist_1_joint.tx, group: translations, element: wrist_1_joint, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.988996267858}
- {name: wrist_1_joint.ty, group: translations, element: wrist_1_joint, axis: ty, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.316872666162}
- name: wrist_1_joint.tz
  group: translations
  element: wrist_1_joint
  axis: tz
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [shoulder_lift_joint.tz]
- {name: wrist_1_joint.rx, group: rotations, element: wrist_1_joint, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.933801594654}
- {name: wrist_1_joint.ry, group: rotations, element: wrist_1_joint, axis: ry, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.890511157871}
- name: wrist_1_joint.rz
  group: offsets
  element: wrist_1_joint
  axis: rz
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [shoulder_lift_joint.rz, elbow_joint.ty, wrist_1_joint.ty]
- {name: wrist_2_joint.tx, group: translations, element: wrist_2_joint, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.765003013161}
- name: wrist_2_joint.ty
  group: translations
  element: wrist_2_joint
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [shoulder_lift_joint.tz]
- {name: wrist_2_joint.tz, group: translations, element: wrist_2_joint, axis: tz, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.955027495857}
- {name: wrist_2_joint.rx, group: rotations, element: wrist_2_joint, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.887241350353}
- name: wrist_2_joint.ry
  group: rotations
  element: wrist_2_joint
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [shoulder_lift_joint.rz, elbow_joint.ty, wrist_1_joint.ty]
- {name: wrist_2_joint.rz, group: offsets, element: wrist_2_joint, axis: rz, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.902472343493}
- {name: wrist_3_joint.tx, group: translations, element: wrist_3_joint, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.269030943275}
- name: wrist_3_joint.ty
  group: translations
  element: wrist_3_joint
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [wrist_2_joint.tz]
- name: wrist_3_joint.tz
  group: translations
  element: wrist_3_joint
  axis: tz
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m7.z, marker.m6.z, marker.m1.z]
- {name: wrist_3_joint.rx, group: rotations, element: wrist_3_joint, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.56429313363}
- name: wrist_3_joint.ry
  group: rotations
  element: wrist_3_joint
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [wrist_2_joint.rz, wrist_3_joint.tx]
- name: wrist_3_joint.rz
  group: offsets
  element: wrist_3_joint
  axis: rz
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m5.x, marker.m4.y, marker.m3.y]
- name: flange_joint.tx
  group: translations
  element: flange_joint
  axis: tx
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m2.x, marker.m1.x, marker.m7.x]
- name: flange_joint.ty
  group: translations
  element: flange_joint
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m1.y, marker.m2.y, marker.m7.y]
- name: flange_joint.tz
  group: translations
  element: flange_joint
  axis: tz
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m7.z, marker.m6.z, marker.m1.z]
- name: flange_joint.rx
  group: rotations
  element: flange_joint
  axis: rx
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m6.y, marker.m3.y, marker.m4.y]
- name: flange_joint.ry
  group: rotations
  element: flange_joint
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m6.x, marker.m3.x, marker.m4.x]
- name: flange_joint.rz
  group: rotations
  element: flange_joint
  axis: rz
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m5.x, marker.m4.y, marker.m3.y]
- {name: marker.m1.x, group: markers, element: m1, axis: x, unit: m, nominal: 0.058, identifiable: true, pivot: 0.998200852394}
- {name: marker.m1.y, group: markers, element: m1, axis: y, unit: m, nominal: -0.013, identifiable: true, pivot: 0.99901293545}
- {name: marker.m1.z, group: markers, element: m1, axis: z, unit: m, nominal: 0.032, identifiable: true, pivot: 0.998496162495}
- {name: marker.m2.x, group: markers, element: m2, axis: x, unit: m, nominal: -0.028, identifiable: true, pivot: 0.998162293892}
- {name: marker.m2.y, group: markers, element: m2, axis: y, unit: m, nominal: -0.019, identifiable: true, pivot: 0.999144301786}
- {name: marker.m2.z, group: markers, element: m2, axis: z, unit: m, nominal: 0.079, identifiable: true, pivot: 0.998588674731}
- {name: marker.m3.x, group: markers, element: m3, axis: x, unit: m, nominal: 0.06, identifiable: true, pivot: 0.997912696415}
- {name: marker.m3.y, group: markers, element: m3, axis: y, unit: m, nominal: 0.049, identifiable: true, pivot: 0.999099934272}
- {name: marker.m3.z, group: markers, element: m3, axis: z, unit: m, nominal: 0.122, identifiable: true, pivot: 0.998557687094}
- {name: marker.m4.x, group: markers, element: m4, axis: x, unit: m, nominal: 0.06, identifiable: true, pivot: 0.998076244532}
- {name: marker.m4.y, group: markers, element: m4, axis: y, unit: m, nominal: -0.002, identifiable: true, pivot: 0.999075942164}
- {name: marker.m4.z, group: markers, element: m4, axis: z, unit: m, nominal: 0.1, identifiable: true, pivot: 0.998492702316}
- {name: marker.m5.x, group: markers, element: m5, axis: x, unit: m, nominal: 0.002, identifiable: true, pivot: 0.997863128007}
- {name: marker.m5.y, group: markers, element: m5, axis: y, unit: m, nominal: 0.079, identifiable: true, pivot: 0.999097362236}
- {name: marker.m5.z, group: markers, element: m5, axis: z, unit: m, nominal: 0.063, identifiable: true, pivot: 0.998647210952}
- {name: marker.m6.x, group: markers, element: m6, axis: x, unit: m, nominal: -0.004, identifiable: true, pivot: 0.998148231705}
- {name: marker.m6.y, group: markers, element: m6, axis: y, unit: m, nominal: -0.048, identifiable: true, pivot: 0.999162652715}
- {name: marker.m6.z, group: markers, element: m6, axis: z, unit: m, nominal: 0.131, identifiable: true, pivot: 0.99850834885}
- {name: marker.m7.x, group: markers, element: m7, axis: x, unit: m, nominal: -0.058, identifiable: true, pivot: 0.997994201561}
- {name: marker.m7.y, group: markers, element: m7, axis: y, unit: m, nominal: 0.037, identifiable: true, pivot: 0.999126004485}
- {name: marker.m7.z, group: markers, element: m7, axis: z, unit: m, nominal: 0.045, identifiable: true, pivot: 0.99865813446}
- {name: compliance.shoulder_pan_joint, group: compliance, element: shoulder_pan_joint, axis: c, unit: rad/(N m), nominal: 0.0,
  identifiable: null}
- {name: compliance.shoulder_lift_joint, group: compliance, element: shoulder_lift_joint, axis: c, unit: rad/(N m), nominal: 0.0,
  identifiable: null}
- {name: compliance.elbow_joint, group: compliance, element: elbow_joint, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: compliance.wrist_1_joint, group: compliance, element: wrist_1_joint, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: compliance.wrist_2_joint, group: compliance, element: wrist_2_joint, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: compliance.wrist_3_joint, group: compliance, element: wrist_3_joint, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: backlash.shoulder_pan_joint, group: backlash, element: shoulder_pan_joint, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.shoulder_lift_joint, group: backlash, element: shoulder_lift_joint, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.elbow_joint, group: backlash, element: elbow_joint, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.wrist_1_joint, group: backlash, element: wrist_1_joint, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.wrist_2_joint, group: backlash, element: wrist_2_joint, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.wrist_3_joint, group: backlash, element: wrist_3_joint, axis: b, unit: rad, nominal: 0.0, identifiable: null}
