<?xml version="1.0"?>
<!-- Franka Research 3 (FR3) written for calib's example cell from Franka's published facts:
     kinematics: the modified (Craig) DH parameters of the FCI documentation, the same as the Panda's
       a = 0 0 0 0.0825 -0.0825 0 0.088, d = 0.333 0 0.316 0 0.384 0 0,
       alpha = 0 -pi/2 pi/2 pi/2 -pi/2 pi/2 pi/2, theta = 0; flange d = 0.107.
     Joint i origin = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i), axis z (motion Rz(q_i) after it),
     so the frame of fr3_linkN is Craig frame N; fr3_joint8 (fixed) = Tz(0.107), the flange.
     Limits: the FR3 datasheet's joint position limits, maximum joint velocities and torques.
     Inertials: the masses, centres of mass and inertia tensors Franka publishes for the FR3
       (franka_description, Apache-2.0, Copyright 2023 Franka Robotics GmbH), rounded to 6 digits.
     Geometry: the Panda example's primitives (the FR3's links have the Panda's shape and frames). -->
<robot name="fr3">
  <material name="fr3_white"><color rgba="0.9 0.9 0.9 1"/></material>
  <material name="fr3_dark"><color rgba="0.25 0.25 0.25 1"/></material>
  <link name="fr3_link0">
    <inertial>
      <origin xyz="-0.0172 0.0004 0.0745" rpy="0 0 0"/>
      <mass value="2.3966"/>
      <inertia ixx="0.009" ixy="0" ixz="0.002" iyy="0.0115" iyz="0" izz="0.0085"/>
    </inertial>
    <visual name="base">
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.14"/></geometry>
      <material name="fr3_dark"/>
    </visual>
    <visual name="base_rear">
      <origin xyz="-0.11 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.12 0.14 0.1"/></geometry>
      <material name="fr3_dark"/>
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
  <joint name="fr3_joint1" type="revolute">
    <parent link="fr3_link0"/>
    <child link="fr3_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7437" upper="2.7437" effort="87" velocity="2.62"/>
  </joint>
  <link name="fr3_link1">
    <inertial>
      <origin xyz="4.128e-07 -0.0181251 -0.0386036" rpy="0 0 0"/>
      <mass value="2.92747"/>
      <inertia ixx="0.0239273" ixy="1.33179e-05" ixz="-0.000114048" iyy="0.0224822" iyz="-0.00199503" izz="0.0063501"/>
    </inertial>
    <visual name="column">
      <origin xyz="0 0 -0.1265" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.133"/></geometry>
      <material name="fr3_white"/>
    </visual>
    <visual name="column_top">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="fr3_white"/>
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
  <joint name="fr3_joint2" type="revolute">
    <parent link="fr3_link1"/>
    <child link="fr3_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7837" upper="1.7837" effort="87" velocity="2.62"/>
  </joint>
  <link name="fr3_link2">
    <inertial>
      <origin xyz="0.00318289 -0.0743222 0.00881461" rpy="0 0 0"/>
      <mass value="2.93554"/>
      <inertia ixx="0.0419389" ixy="0.000202573" ixz="0.00407778" iyy="0.0251451" iyz="-0.00422522" izz="0.0617021"/>
    </inertial>
    <visual name="shoulder_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
      <material name="fr3_white"/>
    </visual>
    <visual name="upper_arm_lower">
      <origin xyz="0 -0.075 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
      <material name="fr3_white"/>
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
  <joint name="fr3_joint3" type="revolute">
    <parent link="fr3_link2"/>
    <child link="fr3_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9007" upper="2.9007" effort="87" velocity="2.62"/>
  </joint>
  <link name="fr3_link3">
    <inertial>
      <origin xyz="0.0407016 -0.00482006 -0.0289731" rpy="0 0 0"/>
      <mass value="2.2449"/>
      <inertia ixx="0.0241014" ixy="0.00240469" ixz="-0.00285627" iyy="0.0197405" iyz="-0.00210421" izz="0.0190445"/>
    </inertial>
    <visual name="upper_arm_upper">
      <origin xyz="0 0 -0.108" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.116"/></geometry>
      <material name="fr3_white"/>
    </visual>
    <visual name="upper_arm_top">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="fr3_white"/>
    </visual>
    <visual name="elbow_housing">
      <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="fr3_white"/>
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
  <joint name="fr3_joint4" type="revolute">
    <parent link="fr3_link3"/>
    <child link="fr3_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0421" upper="-0.1518" effort="87" velocity="2.62"/>
  </joint>
  <link name="fr3_link4">
    <inertial>
      <origin xyz="-0.0459101 0.0630493 -0.00851879" rpy="0 0 0"/>
      <mass value="2.6156"/>
      <inertia ixx="0.03453" ixy="0.0132255" ixz="0.0101514" iyy="0.0288816" iyz="-0.000976283" izz="0.0412547"/>
    </inertial>
    <visual name="elbow_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="fr3_white"/>
    </visual>
    <visual name="forearm_root">
      <origin xyz="-0.0825 0.045 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
      <material name="fr3_white"/>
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
  <joint name="fr3_joint5" type="revolute">
    <parent link="fr3_link4"/>
    <child link="fr3_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8065" upper="2.8065" effort="12" velocity="5.26"/>
  </joint>
  <link name="fr3_link5">
    <inertial>
      <origin xyz="-0.00160396 0.0292536 -0.0972966" rpy="0 0 0"/>
      <mass value="2.32712"/>
      <inertia ixx="0.0516103" ixy="-0.00571517" ixz="-0.00356732" iyy="0.0478773" iyz="0.010674" izz="0.0164236"/>
    </inertial>
    <visual name="forearm_lower">
      <origin xyz="0 0 -0.217" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.114"/></geometry>
      <material name="fr3_white"/>
    </visual>
    <visual name="forearm_upper">
      <origin xyz="-0.02 0 -0.1075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.125"/></geometry>
      <material name="fr3_white"/>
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
  <joint name="fr3_joint6" type="revolute">
    <parent link="fr3_link5"/>
    <child link="fr3_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.5445" upper="4.5169" effort="12" velocity="4.18"/>
  </joint>
  <link name="fr3_link6">
    <inertial>
      <origin xyz="0.0597131 -0.0410295 -0.0101693" rpy="0 0 0"/>
      <mass value="1.81704"/>
      <inertia ixx="0.00541233" ixy="0.00619346" ixz="0.00142193" iyy="0.0140583" iyz="-0.00131408" izz="0.0160808"/>
    </inertial>
    <visual name="wrist_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="fr3_white"/>
    </visual>
    <visual name="joint7_housing">
      <origin xyz="0.088 0.005 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.11"/></geometry>
      <material name="fr3_white"/>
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
  <joint name="fr3_joint7" type="revolute">
    <parent link="fr3_link6"/>
    <child link="fr3_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0159" upper="3.0159" effort="12" velocity="5.26"/>
  </joint>
  <link name="fr3_link7">
    <inertial>
      <origin xyz="0.00452258 0.00862619 -0.0161633" rpy="0 0 0"/>
      <mass value="0.627143"/>
      <inertia ixx="0.000210924" ixy="-2.4333e-05" ixz="4.56448e-05" iyy="0.000177186" iyz="8.74407e-05" izz="5.99319e-05"/>
    </inertial>
    <visual name="flange_body">
      <origin xyz="0 0 0.0835" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.047"/></geometry>
      <material name="fr3_dark"/>
    </visual>
    <collision name="flange_body">
      <origin xyz="0 0 0.0835" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.047"/></geometry>
    </collision>
  </link>
  <link name="fr3_link8"/>
  <!-- flange: Tz(0.107) -->
  <joint name="fr3_joint8" type="fixed">
    <parent link="fr3_link7"/>
    <child link="fr3_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
</robot>
