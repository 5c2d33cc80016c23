<?xml version="1.0"?>
<!-- Franka Emika Panda written for calib's example cell from Franka's published modified
     (Craig) DH parameters (FCI documentation, "Robot and interface specifications"):
       a = 0 0 0 0.0825 -0.0825 0 0.088, d = 0.333 0 0.316 0 0.384 0 0,
       alpha = 0 -pi/2 pi/2 pi/2 -pi/2 pi/2 pi/2, theta = 0; flange d = 0.107.
     Joint i origin = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i), axis z (motion Rz(q_i) after it),
     so the frame of panda_linkN is Craig frame N; panda_joint8 (fixed) = Tz(0.107).
     Limits, velocities and efforts: Franka's published joint-space limits.
     Geometry: primitives only (capsule-like cylinders + spheres), approximate sizes of the real links.
     Inertials: approximate link masses; centres of mass and diagonal inertias computed from the
     primitives (uniform density) - plausible, not identified values. -->
<robot name="panda">
  <material name="panda_white"><color rgba="0.9 0.9 0.9 1"/></material>
  <material name="panda_dark"><color rgba="0.25 0.25 0.25 1"/></material>
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.0352 0 0.0636" rpy="0 0 0"/>
      <mass value="2.8"/>
      <inertia ixx="0.00942" ixy="0" ixz="0" iyy="0.01641" iyz="0" izz="0.01763"/>
    </inertial>
    <visual name="base">
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.14"/></geometry>
      <material name="panda_dark"/>
    </visual>
    <visual name="base_rear">
      <origin xyz="-0.11 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.12 0.14 0.1"/></geometry>
      <material name="panda_dark"/>
    </visual>
    <collision name="base">
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.14"/></geometry>
    </collision>
    <collision name="base_rear">
      <origin xyz="-0.11 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.12 0.14 0.1"/></geometry>
    </collision>
  </link>
  <!-- origin = Rx(alpha0=0) Tx(a0=0) Rz(theta1=0) Tz(d1=0.333) -->
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0 0 -0.1015" rpy="0 0 0"/>
      <mass value="2.74"/>
      <inertia ixx="0.00839" ixy="0" ixz="0" iyy="0.00839" iyz="0" izz="0.00456"/>
    </inertial>
    <visual name="column">
      <origin xyz="0 0 -0.1265" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.133"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="column_top">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="column">
      <origin xyz="0 0 -0.1265" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.133"/></geometry>
    </collision>
    <collision name="column_top">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <!-- origin = Rx(alpha1=-pi/2) Tx(a1=0) Rz(theta2=0) Tz(d2=0) -->
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="0 -0.0388 0" rpy="0 0 0"/>
      <mass value="2.74"/>
      <inertia ixx="0.01113" ixy="0" ixz="0" iyy="0.0059" iyz="0" izz="0.01016"/>
    </inertial>
    <visual name="shoulder_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="upper_arm_lower">
      <origin xyz="0 -0.075 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="shoulder_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
    </collision>
    <collision name="upper_arm_lower">
      <origin xyz="0 -0.075 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
    </collision>
  </link>
  <!-- origin = Rx(alpha2=pi/2) Tx(a2=0) Rz(theta3=0) Tz(d3=0.316) -->
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.0313 0 -0.0523" rpy="0 0 0"/>
      <mass value="2.38"/>
      <inertia ixx="0.00972" ixy="0" ixz="0" iyy="0.01326" iyz="0" izz="0.00815"/>
    </inertial>
    <visual name="upper_arm_upper">
      <origin xyz="0 0 -0.108" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.116"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="upper_arm_top">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="elbow_housing">
      <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="upper_arm_upper">
      <origin xyz="0 0 -0.108" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.116"/></geometry>
    </collision>
    <collision name="upper_arm_top">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="elbow_housing">
      <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <!-- origin = Rx(alpha3=pi/2) Tx(a3=0.0825) Rz(theta4=0) Tz(d4=0) -->
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.0429 0.0234 0" rpy="0 0 0"/>
      <mass value="2.38"/>
      <inertia ixx="0.00646" ixy="0" ixz="0" iyy="0.00867" iyz="0" izz="0.01016"/>
    </inertial>
    <visual name="elbow_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="forearm_root">
      <origin xyz="-0.0825 0.045 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="elbow_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision name="forearm_root">
      <origin xyz="-0.0825 0.045 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
    </collision>
  </link>
  <!-- origin = Rx(alpha4=-pi/2) Tx(a4=-0.0825) Rz(theta5=0) Tz(d5=0.384) -->
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.0086 0 -0.1697" rpy="0 0 0"/>
      <mass value="2.74"/>
      <inertia ixx="0.01343" ixy="0" ixz="0" iyy="0.0137" iyz="0" izz="0.00455"/>
    </inertial>
    <visual name="forearm_lower">
      <origin xyz="0 0 -0.217" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.114"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="forearm_upper">
      <origin xyz="-0.02 0 -0.1075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.125"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="forearm_lower">
      <origin xyz="0 0 -0.217" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.114"/></geometry>
    </collision>
    <collision name="forearm_upper">
      <origin xyz="-0.02 0 -0.1075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.125"/></geometry>
    </collision>
  </link>
  <!-- origin = Rx(alpha5=pi/2) Tx(a5=0) Rz(theta6=0) Tz(d6=0) -->
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.0383 0.0022 0" rpy="0 0 0"/>
      <mass value="1.55"/>
      <inertia ixx="0.00304" ixy="0" ixz="0" iyy="0.00581" iyz="0" izz="0.00573"/>
    </inertial>
    <visual name="wrist_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint7_housing">
      <origin xyz="0.088 0.005 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.11"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="wrist_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision name="joint7_housing">
      <origin xyz="0.088 0.005 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.11"/></geometry>
    </collision>
  </link>
  <!-- origin = Rx(alpha6=pi/2) Tx(a6=0.088) Rz(theta7=0) Tz(d7=0) -->
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0 0 0.0835" rpy="0 0 0"/>
      <mass value="0.54"/>
      <inertia ixx="0.00044" ixy="0" ixz="0" iyy="0.00044" iyz="0" izz="0.00068"/>
    </inertial>
    <visual name="flange_body">
      <origin xyz="0 0 0.0835" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.047"/></geometry>
      <material name="panda_dark"/>
    </visual>
    <collision name="flange_body">
      <origin xyz="0 0 0.0835" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.047"/></geometry>
    </collision>
  </link>
  <link name="panda_link8"/>
  <!-- flange: Tz(0.107) -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
</robot>
