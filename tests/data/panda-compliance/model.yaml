schema: calib/model
schema_version: 1
calib_version: 0.1.0
created: '2026-12-13T16:09:07+00:00'
inputs:
  cell: {path: ../../../example_cell/panda/cell.yaml, sha256: a21b848825b3c9feec02379649febb9f4635bf7135be80e0a696515ef5e63806}
  urdf: {path: ../../../example_cell/panda/panda.urdf, sha256: 8edfb44c650b20042cde0556e9fd19da3467bb6433ea67816d36cc89c1b03bde}
cell: {name: panda-cell}
robot:
  base_link: panda_link0
  tool_link: panda_link8
  chain: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7, panda_joint8]
joints:
- {name: panda_joint1, type: revolute, lower: -2.8973, upper: 2.8973}
- {name: panda_joint2, type: revolute, lower: -1.7628, upper: 1.7628}
- {name: panda_joint3, type: revolute, lower: -2.8973, upper: 2.8973}
- {name: panda_joint4, type: revolute, lower: -3.0718, upper: -0.0698}
- {name: panda_joint5, type: revolute, lower: -2.8973, upper: 2.8973}
- {name: panda_joint6, type: revolute, lower: -0.0175, upper: 3.7525}
- {name: panda_joint7, type: revolute, lower: -2.8973, upper: 2.8973}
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
  n_parameters: 75
  rank: 49
  identifiable: {base: 6, robot: 22, markers: 21}
  condition_number: 9.296500206496573
parameters:
- {name: base.tx, group: base, element: base, axis: tx, unit: m, nominal: 0.0, identifiable: true, pivot: 1.0}
- {name: base.ty, group: base, element: base, axis: ty, unit: m, nominal: 0.0, identifiable: true, pivot: 1.0}
- {name: base.tz, group: base, element: base, axis: tz, unit: m, nominal: 0.0, identifiable: true, pivot: 1.0}
- {name: base.rx, group: base, element: base, axis: rx, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.655616999796}
- {name: base.ry, group: base, element: base, axis: ry, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.66617435992}
- {name: base.rz, group: base, element: base, axis: rz, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.993399738957}
- name: panda_joint1.tx
  group: translations
  element: panda_joint1
  axis: tx
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.tx]
- name: panda_joint1.ty
  group: translations
  element: panda_joint1
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.ty]
- name: panda_joint1.tz
  group: translations
  element: panda_joint1
  axis: tz
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.tz]
- name: panda_joint1.rx
  group: rotations
  element: panda_joint1
  axis: rx
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.rx, base.ty]
- name: panda_joint1.ry
  group: rotations
  element: panda_joint1
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.ry, base.tx]
- name: panda_joint1.rz
  group: offsets
  element: panda_joint1
  axis: rz
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.rz]
- {name: panda_joint2.tx, group: translations, element: panda_joint2, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.952913825944}
- name: panda_joint2.ty
  group: translations
  element: panda_joint2
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.tz]
- {name: panda_joint2.tz, group: translations, element: panda_joint2, axis: tz, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.954960455169}
- {name: panda_joint2.rx, group: rotations, element: panda_joint2, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.842477833249}
- name: panda_joint2.ry
  group: rotations
  element: panda_joint2
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [base.rz]
- {name: panda_joint2.rz, group: offsets, element: panda_joint2, axis: rz, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.868214109007}
- {name: panda_joint3.tx, group: translations, element: panda_joint3, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.635982961839}
- name: panda_joint3.ty
  group: translations
  element: panda_joint3
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint2.tz]
- {name: panda_joint3.tz, group: translations, element: panda_joint3, axis: tz, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.781908625828}
- {name: panda_joint3.rx, group: rotations, element: panda_joint3, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.733215550406}
- name: panda_joint3.ry
  group: rotations
  element: panda_joint3
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint2.rz, panda_joint3.tx]
- {name: panda_joint3.rz, group: offsets, element: panda_joint3, axis: rz, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.867881222608}
- {name: panda_joint4.tx, group: translations, element: panda_joint4, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.968234628941}
- name: panda_joint4.ty
  group: translations
  element: panda_joint4
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint3.tz]
- {name: panda_joint4.tz, group: translations, element: panda_joint4, axis: tz, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.553335772568}
- {name: panda_joint4.rx, group: rotations, element: panda_joint4, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.907646094476}
- name: panda_joint4.ry
  group: rotations
  element: panda_joint4
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint3.rz, panda_joint4.tz]
- {name: panda_joint4.rz, group: offsets, element: panda_joint4, axis: rz, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.802242044212}
- {name: panda_joint5.tx, group: translations, element: panda_joint5, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.364249603988}
- name: panda_joint5.ty
  group: translations
  element: panda_joint5
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint4.tz]
- {name: panda_joint5.tz, group: translations, element: panda_joint5, axis: tz, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.737086557395}
- {name: panda_joint5.rx, group: rotations, element: panda_joint5, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.770852534089}
- name: panda_joint5.ry
  group: rotations
  element: panda_joint5
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint4.rz, panda_joint5.tx, panda_joint5.tz]
- {name: panda_joint5.rz, group: offsets, element: panda_joint5, axis: rz, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.916499814072}
- {name: panda_joint6.tx, group: translations, element: panda_joint6, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.839383760463}
- name: panda_joint6.ty
  group: translations
  element: panda_joint6
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint5.tz]
- {name: panda_joint6.tz, group: translations, element: panda_joint6, axis: tz, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.800871471505}
- {name: panda_joint6.rx, group: rotations, element: panda_joint6, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.763740234622}
- name: panda_joint6.ry
  group: rotations
  element: panda_joint6
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint5.rz]
- {name: panda_joint6.rz, group: offsets, element: panda_joint6, axis: rz, unit: rad, nominal: 0.0, identifiable: true, pivot: 0.760887649342}
- {name: panda_joint7.tx, group: translations, element: panda_joint7, axis: tx, unit: m, nominal: 0.0, identifiable: true,
  pivot: 0.279560798509}
- name: panda_joint7.ty
  group: translations
  element: panda_joint7
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint6.tz]
- name: panda_joint7.tz
  group: translations
  element: panda_joint7
  axis: tz
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m3.z, marker.m2.z, marker.m1.z]
- {name: panda_joint7.rx, group: rotations, element: panda_joint7, axis: rx, unit: rad, nominal: 0.0, identifiable: true,
  pivot: 0.274948377522}
- name: panda_joint7.ry
  group: rotations
  element: panda_joint7
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [panda_joint6.rz, marker.m2.z, marker.m3.z]
- name: panda_joint7.rz
  group: offsets
  element: panda_joint7
  axis: rz
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m5.x, marker.m3.y, marker.m4.y]
- name: panda_joint8.tx
  group: translations
  element: panda_joint8
  axis: tx
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m2.x, marker.m6.x, marker.m4.x]
- name: panda_joint8.ty
  group: translations
  element: panda_joint8
  axis: ty
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m6.y, marker.m4.y, marker.m5.y]
- name: panda_joint8.tz
  group: translations
  element: panda_joint8
  axis: tz
  unit: m
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m3.z, marker.m2.z, marker.m1.z]
- name: panda_joint8.rx
  group: rotations
  element: panda_joint8
  axis: rx
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m6.y, marker.m3.y, marker.m4.y]
- name: panda_joint8.ry
  group: rotations
  element: panda_joint8
  axis: ry
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m6.x, marker.m3.x, marker.m4.x]
- name: panda_joint8.rz
  group: rotations
  element: panda_joint8
  axis: rz
  unit: rad
  nominal: 0.0
  identifiable: false
  pivot: 0.0
  absorbed_by: [marker.m5.x, marker.m3.y, marker.m4.y]
- {name: marker.m1.x, group: markers, element: m1, axis: x, unit: m, nominal: 0.058, identifiable: true, pivot: 0.99892590692}
- {name: marker.m1.y, group: markers, element: m1, axis: y, unit: m, nominal: -0.013, identifiable: true, pivot: 0.997946745406}
- {name: marker.m1.z, group: markers, element: m1, axis: z, unit: m, nominal: 0.032, identifiable: true, pivot: 0.998374089973}
- {name: marker.m2.x, group: markers, element: m2, axis: x, unit: m, nominal: -0.028, identifiable: true, pivot: 0.998980180952}
- {name: marker.m2.y, group: markers, element: m2, axis: y, unit: m, nominal: -0.019, identifiable: true, pivot: 0.998076970048}
- {name: marker.m2.z, group: markers, element: m2, axis: z, unit: m, nominal: 0.079, identifiable: true, pivot: 0.998287942672}
- {name: marker.m3.x, group: markers, element: m3, axis: x, unit: m, nominal: 0.06, identifiable: true, pivot: 0.998921791617}
- {name: marker.m3.y, group: markers, element: m3, axis: y, unit: m, nominal: 0.049, identifiable: true, pivot: 0.997836342664}
- {name: marker.m3.z, group: markers, element: m3, axis: z, unit: m, nominal: 0.122, identifiable: true, pivot: 0.998329464316}
- {name: marker.m4.x, group: markers, element: m4, axis: x, unit: m, nominal: 0.06, identifiable: true, pivot: 0.998973428566}
- {name: marker.m4.y, group: markers, element: m4, axis: y, unit: m, nominal: -0.002, identifiable: true, pivot: 0.997849217453}
- {name: marker.m4.z, group: markers, element: m4, axis: z, unit: m, nominal: 0.1, identifiable: true, pivot: 0.998352562924}
- {name: marker.m5.x, group: markers, element: m5, axis: x, unit: m, nominal: 0.002, identifiable: true, pivot: 0.998786553074}
- {name: marker.m5.y, group: markers, element: m5, axis: y, unit: m, nominal: 0.079, identifiable: true, pivot: 0.998009899266}
- {name: marker.m5.z, group: markers, element: m5, axis: z, unit: m, nominal: 0.063, identifiable: true, pivot: 0.99824570547}
- {name: marker.m6.x, group: markers, element: m6, axis: x, unit: m, nominal: -0.004, identifiable: true, pivot: 0.999048649232}
- {name: marker.m6.y, group: markers, element: m6, axis: y, unit: m, nominal: -0.048, identifiable: true, pivot: 0.997940902303}
- {name: marker.m6.z, group: markers, element: m6, axis: z, unit: m, nominal: 0.131, identifiable: true, pivot: 0.998299892912}
- {name: marker.m7.x, group: markers, element: m7, axis: x, unit: m, nominal: -0.058, identifiable: true, pivot: 0.998840404449}
- {name: marker.m7.y, group: markers, element: m7, axis: y, unit: m, nominal: 0.037, identifiable: true, pivot: 0.998120970362}
- {name: marker.m7.z, group: markers, element: m7, axis: z, unit: m, nominal: 0.045, identifiable: true, pivot: 0.998196546361}
- {name: compliance.panda_joint1, group: compliance, element: panda_joint1, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: compliance.panda_joint2, group: compliance, element: panda_joint2, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: compliance.panda_joint3, group: compliance, element: panda_joint3, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: compliance.panda_joint4, group: compliance, element: panda_joint4, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: compliance.panda_joint5, group: compliance, element: panda_joint5, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: compliance.panda_joint6, group: compliance, element: panda_joint6, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: compliance.panda_joint7, group: compliance, element: panda_joint7, axis: c, unit: rad/(N m), nominal: 0.0, identifiable: null}
- {name: backlash.panda_joint1, group: backlash, element: panda_joint1, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.panda_joint2, group: backlash, element: panda_joint2, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.panda_joint3, group: backlash, element: panda_joint3, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.panda_joint4, group: backlash, element: panda_joint4, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.panda_joint5, group: backlash, element: panda_joint5, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.panda_joint6, group: backlash, element: panda_joint6, axis: b, unit: rad, nominal: 0.0, identifiable: null}
- {name: backlash.panda_joint7, group: backlash, element: panda_joint7, axis: b, unit: rad, nominal: 0.0, identifiable: null}
