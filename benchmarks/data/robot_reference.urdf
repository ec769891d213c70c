<?xml version="1.0"?>
<!--
  legocli robot: a MiR100-like differential base, a UR5 arm and a Robotiq-85-like parallel gripper,
  with two optical camera frames. Loaded by PyBullet (the simulation) and by Pinocchio (the arm
  kinematics): this file is the single source of truth for geometry, limits and camera extrinsics.

  Conventions
  - base_link: on the ground, midway between the drive wheels; x forward, y left, z up.
  - UR5: standard Denavit-Hartenberg parameters (a, d, alpha) of Universal Robots. Joint i has origin
    xyz="a_{i-1} 0 d_{i-1}" rpy="alpha_{i-1} 0 0" and turns about its z axis, so that
    T_ur5base_tool0 = prod_i Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i) exactly (tool0 closes the chain with d6).
  - Camera links are optical frames: z along the optical axis, x to the image right, y to the image bottom.
  - Primitive collision shapes only (no meshes): the physics step rate depends on it.
  - Inertias are those of solid boxes/cylinders of the stated mass and size, about the link's centre of mass.
-->
<robot name="legocli_mir_ur5">

  <material name="body_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="ur_blue"><color rgba="0.45 0.62 0.80 1"/></material>
  <material name="ur_grey"><color rgba="0.75 0.75 0.78 1"/></material>

  <!-- ============================== mobile base ============================== -->
  <link name="base_link">
    <!-- 70 kg: centre of mass over the wheel axle, low in the body (batteries). -->
    <inertial>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <mass value="70.0"/>
      <inertia ixx="2.567" ixy="0" ixz="0" iyy="5.330" iyz="0" izz="6.687"/>
    </inertial>
    <!-- body: 0.90 x 0.58 m, from 0.03 m to 0.352 m above the ground -->
    <visual>
      <origin xyz="0 0 0.191" rpy="0 0 0"/>
      <geometry><box size="0.90 0.58 0.322"/></geometry>
      <material name="body_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.191" rpy="0 0 0"/>
      <geometry><box size="0.90 0.58 0.322"/></geometry>
    </collision>
    <!-- arm pedestal from the top of the body (0.352 m) up to the UR5 mount (0.42 m) -->
    <visual>
      <origin xyz="0.30 0 0.386" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.068"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.30 0 0.386" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.068"/></geometry>
    </collision>
    <!-- four passive casters: frictionless spheres touching the ground (centre z = radius) -->
    <collision>
      <origin xyz="0.35 0.20 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.35 -0.20 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.35 0.20 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.35 -0.20 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
    <!-- Zero friction on the whole base link: the casters then act as free-rolling casters.
         A stiff but compliant contact (3e6 N/m) plays the part of the real robot's suspension: with six
         rigid contacts the load split between wheels and casters is arbitrary and the drive wheels can be
         left without traction; this way the wheels carry the weight and the casters only the moment
         (front casters sink ~20 um, pitch < 1e-4 rad). -->
    <contact>
      <lateral_friction value="0"/>
      <stiffness value="3.0e6"/>
      <damping value="2.0e4"/>
      <rolling_friction value="0"/>
      <spinning_friction value="0"/>
    </contact>
  </link>

  <!-- Drive wheels: positive joint velocity about +y rolls the robot forward (+x) on both sides. -->
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel_link"/>
    <origin xyz="0 0.2225 0.0625" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" velocity="16"/>
  </joint>
  <link name="left_wheel_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0022198" ixy="0" ixz="0" iyy="0.0039063" iyz="0" izz="0.0022198"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0625" length="0.04"/></geometry>
      <material name="dark"/>
    </visual>
    <!-- A sphere of the wheel radius, not a cylinder: one exact contact point under the axle. PyBullet
         loads a URDF cylinder as a 32-sided hull with a 1 mm margin (unless URDF_USE_IMPLICIT_CYLINDER),
         which would make the wheel roll 1 mm larger and bump on its flats. The sphere stays inside the
         body's footprint (|y| <= 0.285 < 0.29), so it touches nothing but the ground. -->
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0625"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <rolling_friction value="0"/>
      <spinning_friction value="0"/>
    </contact>
  </link>

  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel_link"/>
    <origin xyz="0 -0.2225 0.0625" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" velocity="16"/>
  </joint>
  <link name="right_wheel_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0022198" ixy="0" ixz="0" iyy="0.0039063" iyz="0" izz="0.0022198"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0625" length="0.04"/></geometry>
      <material name="dark"/>
    </visual>
    <!-- A sphere of the wheel radius, not a cylinder: one exact contact point under the axle. PyBullet
         loads a URDF cylinder as a 32-sided hull with a 1 mm margin (unless URDF_USE_IMPLICIT_CYLINDER),
         which would make the wheel roll 1 mm larger and bump on its flats. The sphere stays inside the
         body's footprint (|y| <= 0.285 < 0.29), so it touches nothing but the ground. -->
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0625"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <rolling_friction value="0"/>
      <spinning_friction value="0"/>
    </contact>
  </link>

  <!-- ============================== UR5 arm ============================== -->
  <!-- ur5_base_link is the DH frame 0 of the UR5 (z along the shoulder-pan axis). -->
  <joint name="ur5_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ur5_base_link"/>
    <origin xyz="0.30 0 0.42" rpy="0 0 -1.5707963267948966"/>
  </joint>
  <link name="ur5_base_link">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.006825" ixy="0" ixz="0" iyy="0.006825" iyz="0" izz="0.01125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.06"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.06"/></geometry>
    </collision>
  </link>

  <!-- joint 1: a0 = 0, d0 = 0, alpha0 = 0 -->
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="ur5_base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.007770" ixy="0" ixz="0" iyy="0.007770" iyz="0" izz="0.006660"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>

  <!-- joint 2: a1 = 0, d1 = 0.089159, alpha1 = pi/2 -->
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <!-- The real upper arm sits 0.136 m along the shoulder axis; the DH chain keeps only the net offset d4. -->
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.136" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.012237" ixy="0" ixz="0" iyy="0.132450" iyz="0" izz="0.132450"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.18"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <visual>
      <origin xyz="-0.2125 0 0.136" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.054" length="0.425"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.425 0 0.076" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.15"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.18"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.2125 0 0.136" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.054" length="0.425"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.425 0 0.076" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.15"/></geometry>
    </collision>
  </link>

  <!-- joint 3: a2 = -0.425, d2 = 0, alpha2 = 0 -->
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.19612 0 0.016" rpy="0 0 0"/>
      <mass value="2.275"/>
      <inertia ixx="0.0023034" ixy="0" ixz="0" iyy="0.030321" iyz="0" izz="0.030321"/>
    </inertial>
    <visual>
      <origin xyz="-0.19612 0 0.016" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.39225"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.19612 0 0.016" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.39225"/></geometry>
    </collision>
  </link>

  <!-- joint 4: a3 = -0.39225, d3 = 0, alpha3 = 0 -->
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0020799" ixy="0" ixz="0" iyy="0.0020799" iyz="0" izz="0.0012342"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
    </collision>
  </link>

  <!-- joint 5: a4 = 0, d4 = 0.10915, alpha4 = pi/2 -->
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.10915" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0018462" ixy="0" ixz="0" iyy="0.0018462" iyz="0" izz="0.0012342"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.11"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.11"/></geometry>
    </collision>
  </link>

  <!-- joint 6: a5 = 0, d5 = 0.09465, alpha5 = -pi/2 -->
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="0.00014238" ixy="0" ixz="0" iyy="0.00014238" iyz="0" izz="0.00019025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.055"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.055"/></geometry>
    </collision>
  </link>

  <!-- tool flange: a6 = 0, d6 = 0.0823, alpha6 = 0; z points out of the flange -->
  <joint name="tool0_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>
  <link name="tool0">
    <!-- frame only: explicit zero mass (PyBullet would otherwise assign 1 kg to a link without inertial) -->
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- ============================== gripper ============================== -->
  <!-- Palm from the flange (z = 0) to z = 0.09; fingers z = 0.09 .. 0.15, pads on the last 0.03 m. -->
  <joint name="gripper_mount_joint" type="fixed">
    <parent link="tool0"/>
    <child link="gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_palm_link">
    <inertial>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0016667" ixy="0" ixz="0" iyy="0.0007800" iyz="0" izz="0.0013667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><box size="0.06 0.13 0.09"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><box size="0.06 0.13 0.09"/></geometry>
    </collision>
  </link>

  <!-- Finger joints: 0 = closed (pads touch at y = 0), 0.0425 = fully open (85 mm between pads).
       Left moves along +y of the palm, right along -y, for the same positive joint value. -->
  <joint name="left_finger_joint" type="prismatic">
    <parent link="gripper_palm_link"/>
    <child link="left_finger_link"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0425" effort="100" velocity="0.1"/>
  </joint>
  <link name="left_finger_link">
    <inertial>
      <origin xyz="0 0.008 0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.7e-05" iyz="0" izz="3.0e-06"/>
    </inertial>
    <!-- knuckle, set back from the grasp plane -->
    <visual>
      <origin xyz="0 0.012 0.0175" rpy="0 0 0"/>
      <geometry><box size="0.022 0.012 0.035"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.012 0.0175" rpy="0 0 0"/>
      <geometry><box size="0.022 0.012 0.035"/></geometry>
    </collision>
    <!-- pad: inner face on the joint's zero plane -->
    <visual>
      <origin xyz="0 0.004 0.045" rpy="0 0 0"/>
      <geometry><box size="0.022 0.008 0.03"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0.004 0.045" rpy="0 0 0"/>
      <geometry><box size="0.022 0.008 0.03"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.5"/>
      <spinning_friction value="0.01"/>
    </contact>
  </link>

  <joint name="right_finger_joint" type="prismatic">
    <parent link="gripper_palm_link"/>
    <child link="right_finger_link"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0425" effort="100" velocity="0.1"/>
  </joint>
  <link name="right_finger_link">
    <inertial>
      <origin xyz="0 -0.008 0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.7e-05" iyz="0" izz="3.0e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.012 0.0175" rpy="0 0 0"/>
      <geometry><box size="0.022 0.012 0.035"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 -0.012 0.0175" rpy="0 0 0"/>
      <geometry><box size="0.022 0.012 0.035"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.004 0.045" rpy="0 0 0"/>
      <geometry><box size="0.022 0.008 0.03"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.004 0.045" rpy="0 0 0"/>
      <geometry><box size="0.022 0.008 0.03"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.5"/>
      <spinning_friction value="0.01"/>
    </contact>
  </link>

  <!-- Tool centre point: midway between the pads, where a grasped brick's centre sits; axes as tool0. -->
  <joint name="tcp_joint" type="fixed">
    <parent link="gripper_palm_link"/>
    <child link="tcp_link"/>
    <origin xyz="0 0 0.135" rpy="0 0 0"/>
  </joint>
  <link name="tcp_link">
    <!-- frame only: explicit zero mass (PyBullet would otherwise assign 1 kg to a link without inertial) -->
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- ============================== cameras (optical frames, nothing to render or collide) ============================== -->
  <!-- Upper camera: 0.9 m ahead, 3.0 m up, looking straight down; x_opt = -y_base, y_opt = -x_base
       (the top of the image is the robot's forward direction). -->
  <joint name="upper_camera_joint" type="fixed">
    <parent link="base_link"/>
    <child link="upper_camera_link"/>
    <origin xyz="0.9 0 3.0" rpy="3.141592653589793 0 -1.5707963267948966"/>
  </joint>
  <link name="upper_camera_link">
    <!-- frame only: explicit zero mass (PyBullet would otherwise assign 1 kg to a link without inertial) -->
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- Lower camera: (0.5, 0, 0.3), looking forward and pitched 0.6 rad down; x_opt = -y_base.
       rpy roll = -(pi/2 + 0.6) turns the optical axis from -z down to 0.6 rad below the horizon. -->
  <joint name="lower_camera_joint" type="fixed">
    <parent link="base_link"/>
    <child link="lower_camera_link"/>
    <origin xyz="0.5 0 0.3" rpy="-2.1707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="lower_camera_link">
    <!-- frame only: explicit zero mass (PyBullet would otherwise assign 1 kg to a link without inertial) -->
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

</robot>
