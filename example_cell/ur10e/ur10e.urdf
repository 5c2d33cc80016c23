<?xml version="1.0"?>
<!-- UR10e written for calib's example cell from Universal Robots' published standard DH
     parameters (UR "DH parameters for calculations of kinematics and dynamics"):
       d1=0.1807 a2=-0.6127 a3=-0.57155 d4=0.17415 d5=0.11985 d6=0.11655
       alpha1=pi/2 alpha4=pi/2 alpha5=-pi/2 (all other a, d, alpha and theta offsets 0).
     Standard DH row i: T_i = Rz(theta_i + q_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
     Joint i origin = Tx(a_{i-1}) Rx(alpha_{i-1}) Rz(theta_i) Tz(d_i), axis z (motion Rz(q_i) after it);
     flange_joint = Tx(a_6) Rx(alpha_6) = identity. So the product of the six DH rows equals the
     base_link -> flange transform exactly, and `flange` is DH frame 6.
     Note: the frame of link i is DH frame i-1 turned by q_i and shifted by d_i (it sits ON joint i's
     axis), i.e. DH frame i * inv(Tx(a_i) Rx(alpha_i)).
     Geometry: primitives only (cylinders), approximate sizes of the real arm, including its lateral
     shoulder (0.176) and elbow (0.137) offsets, which cancel to d4 in the DH model.
     Inertials: UR's published link masses; centres of mass and diagonal inertias computed from the
     primitives (uniform density) - plausible, not identified values. -->
<robot name="ur10e">
  <material name="ur_grey"><color rgba="0.7 0.7 0.7 1"/></material>
  <material name="ur_blue"><color rgba="0.2 0.4 0.7 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.00896" ixy="0" ixz="0" iyy="0.00896" iyz="0" izz="0.01125"/>
    </inertial>
    <visual name="base_housing">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.1"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision name="base_housing">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.1"/></geometry>
    </collision>
  </link>
  <!-- origin = Tz(d1=0.1807) Rz(theta1=0) -->
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.1807" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330" velocity="2.094"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.0175 -0.0127" rpy="0 0 0"/>
      <mass value="7.369"/>
      <inertia ixx="0.03267" ixy="0" ixz="0" iyy="0.02174" iyz="0" izz="0.03165"/>
    </inertial>
    <visual name="shoulder_column">
      <origin xyz="0 0 -0.0425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.085"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <visual name="shoulder_housing">
      <origin xyz="0 -0.025 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.2"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision name="shoulder_column">
      <origin xyz="0 0 -0.0425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.085"/></geometry>
    </collision>
    <collision name="shoulder_housing">
      <origin xyz="0 -0.025 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.2"/></geometry>
    </collision>
  </link>
  <!-- origin = Tx(a1=0) Rx(alpha1=pi/2) Rz(theta2=0) Tz(d2=0) -->
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330" velocity="2.094"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.3197 0 0.1736" rpy="0 0 0"/>
      <mass value="13.051"/>
      <inertia ixx="0.02715" ixy="0" ixz="0" iyy="0.79144" iyz="0" izz="0.7912"/>
    </inertial>
    <visual name="shoulder_cap">
      <origin xyz="0 0 0.1775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.115"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual name="upper_arm_tube">
      <origin xyz="-0.30635 0 0.176" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.054" length="0.6127"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual name="elbow_housing">
      <origin xyz="-0.6127 0 0.165" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.14"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision name="shoulder_cap">
      <origin xyz="0 0 0.1775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.115"/></geometry>
    </collision>
    <collision name="upper_arm_tube">
      <origin xyz="-0.30635 0 0.176" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.054" length="0.6127"/></geometry>
    </collision>
    <collision name="elbow_housing">
      <origin xyz="-0.6127 0 0.165" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.14"/></geometry>
    </collision>
  </link>
  <!-- origin = Tx(a2=-0.6127) Rx(alpha2=0) Rz(theta3=0) Tz(d3=0) -->
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.6127 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.14"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.2676 0 0.0427" rpy="0 0 0"/>
      <mass value="3.989"/>
      <inertia ixx="0.00544" ixy="0" ixz="0" iyy="0.18886" iyz="0" izz="0.18812"/>
    </inertial>
    <visual name="elbow_cap">
      <origin xyz="0 0 0.0425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.105"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <visual name="forearm_tube">
      <origin xyz="-0.285775 0 0.039" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.57155"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <visual name="wrist_1_housing">
      <origin xyz="-0.57155 0 0.059075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.13015"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision name="elbow_cap">
      <origin xyz="0 0 0.0425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.105"/></geometry>
    </collision>
    <collision name="forearm_tube">
      <origin xyz="-0.285775 0 0.039" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.57155"/></geometry>
    </collision>
    <collision name="wrist_1_housing">
      <origin xyz="-0.57155 0 0.059075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.13015"/></geometry>
    </collision>
  </link>
  <!-- origin = Tx(a3=-0.57155) Rx(alpha3=0) Rz(theta4=0) Tz(d4=0.17415) -->
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.57155 0 0.17415" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.14"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.015 0" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.00358" ixy="0" ixz="0" iyy="0.00213" iyz="0" izz="0.00358"/>
    </inertial>
    <visual name="wrist_2_housing">
      <origin xyz="0 -0.015 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision name="wrist_2_housing">
      <origin xyz="0 -0.015 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
    </collision>
  </link>
  <!-- origin = Tx(a4=0) Rx(alpha4=pi/2) Rz(theta5=0) Tz(d5=0.11985) -->
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 -0.11985 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.14"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.015 0" rpy="0 0 0"/>
      <mass value="1.98"/>
      <inertia ixx="0.00338" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.00338"/>
    </inertial>
    <visual name="wrist_3_housing">
      <origin xyz="0 0.015 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision name="wrist_3_housing">
      <origin xyz="0 0.015 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
    </collision>
  </link>
  <!-- origin = Tx(a5=0) Rx(alpha5=-pi/2) Rz(theta6=0) Tz(d6=0.11655) -->
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0.11655 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.14"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 -0.0208" rpy="0 0 0"/>
      <mass value="0.615"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.00062"/>
    </inertial>
    <visual name="flange_disc">
      <origin xyz="0 0 -0.02075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.0415"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision name="flange_disc">
      <origin xyz="0 0 -0.02075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.0415"/></geometry>
    </collision>
  </link>
  <link name="flange"/>
  <!-- Tx(a6) Rx(alpha6) = identity: flange = DH frame 6 -->
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
