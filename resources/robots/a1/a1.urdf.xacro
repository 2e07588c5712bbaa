<?xml version="1.0"?>
<!--
  Unitree A1, simplified rigid-body description (primitives only, no meshes).

  One link per rigid body that moves on its own: base + 4 x (hip, thigh, calf, foot).
  Every link frame is parallel to the base frame at zero joint angles and sits on the joint it
  hangs from: hip joints turn about +x, thigh and calf joints about +y.
  Numbers read off the public A1 description shipped with legged_gym (MPL-2.0, Unitree); see README.md.

  Leg macro signs: sx = +1 front / -1 rear, sy = +1 left / -1 right. Leg numbers are written for
  the front-left (FL) leg. The hip's mass properties mirror in x and y; thigh and calf are the same
  part front and rear, so theirs mirror in y only.
-->
<robot name="a1" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <xacro:include filename="../common/inertial.xacro"/>

  <!-- ============================ actuators / limits ============================ -->
  <xacro:property name="hip_effort" value="20.0"/>     <!-- N m -->
  <xacro:property name="hip_velocity" value="52.4"/>   <!-- rad/s -->
  <xacro:property name="leg_effort" value="55.0"/>     <!-- N m, thigh and calf -->
  <xacro:property name="leg_velocity" value="28.6"/>   <!-- rad/s, thigh and calf -->
  <xacro:property name="hip_lower" value="-0.802851455917"/>
  <xacro:property name="hip_upper" value="0.802851455917"/>
  <xacro:property name="thigh_lower" value="-1.0471975512"/>
  <xacro:property name="thigh_upper" value="4.18879020479"/>
  <xacro:property name="calf_lower" value="-2.69653369433"/>
  <xacro:property name="calf_upper" value="-0.916297857297"/>

  <!-- ========================== kinematics (FL leg, m) ========================== -->
  <xacro:property name="hip_x" value="0.183"/>        <!-- base -> hip joint -->
  <xacro:property name="hip_y" value="0.047"/>
  <xacro:property name="thigh_y" value="0.08505"/>    <!-- hip joint -> thigh joint -->
  <xacro:property name="thigh_length" value="0.2"/>   <!-- thigh joint -> calf joint, straight down -->
  <xacro:property name="calf_length" value="0.2"/>    <!-- calf joint -> foot centre, straight down -->

  <!-- ===================== mass properties (FL leg; base merged) ===================== -->
  <!-- com = [x, y, z] in the link frame; inertia = [ixx, ixy, ixz, iyy, iyz, izz] about the com (kg m^2) -->
  <xacro:property name="base_mass"    value="4.714"/>
  <xacro:property name="base_com"     value="${[0.012728, 0.002186, 0.000515]}"/>
  <xacro:property name="base_inertia" value="${[1.693994e-02, 8.387418e-05, 5.976724e-04, 5.667919e-02, 2.513287e-05, 6.481377e-02]}"/>

  <xacro:property name="hip_mass"    value="0.696"/>
  <xacro:property name="hip_com"     value="${[-0.003311, 0.000635, 0.000031]}"/>
  <xacro:property name="hip_inertia" value="${[4.69246e-04, -9.409e-06, -3.42e-07, 8.0749e-04, -4.66e-07, 5.52929e-04]}"/>

  <xacro:property name="thigh_mass"    value="1.013"/>
  <xacro:property name="thigh_com"     value="${[-0.003237, -0.022327, -0.027326]}"/>
  <xacro:property name="thigh_inertia" value="${[5.529065e-03, 4.825e-06, 3.43869e-04, 5.139339e-03, 2.2448e-05, 1.367788e-03]}"/>

  <xacro:property name="calf_mass"    value="0.166"/>
  <xacro:property name="calf_com"     value="${[0.006435, 0.0, -0.107388]}"/>
  <xacro:property name="calf_inertia" value="${[2.997972e-03, 0.0, -1.41163e-04, 3.014022e-03, 0.0, 3.2426e-05]}"/>

  <xacro:property name="foot_mass"    value="0.06"/>
  <xacro:property name="foot_com"     value="${[0.0, 0.0, 0.0]}"/>
  <xacro:property name="foot_inertia" value="${[9.6e-06, 0.0, 0.0, 9.6e-06, 0.0, 9.6e-06]}"/>

  <!-- ========================= collision primitives (m) ========================= -->
  <xacro:property name="trunk_size" value="0.267 0.194 0.114"/>
  <xacro:property name="thigh_box" value="0.034 0.0245 0.2"/>   <!-- along the thigh, centred at its middle -->
  <xacro:property name="calf_box" value="0.016 0.016 0.2"/>     <!-- along the calf, centred at its middle -->
  <xacro:property name="foot_radius" value="0.02"/>

  <!-- ============================ visual-only sizes ============================ -->
  <xacro:property name="hip_vis_radius" value="0.046"/>
  <xacro:property name="hip_vis_length" value="0.04"/>
  <xacro:property name="half_pi" value="${pi/2}"/>

  <material name="a1_dark"><color rgba="0.12 0.15 0.2 1"/></material>
  <material name="a1_grey"><color rgba="0.55 0.57 0.6 1"/></material>
  <material name="black"><color rgba="0.08 0.08 0.08 1"/></material>

  <!-- ================================== base ================================== -->
  <!-- The reference's massless base, its trunk and its 1 g IMU link, merged. -->
  <link name="base">
    <xacro:mirrored_inertial sx="1" sy="1" mass="${base_mass}" com="${base_com}" inertia="${base_inertia}"/>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="${trunk_size}"/></geometry>
      <material name="a1_dark"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="${trunk_size}"/></geometry>
    </collision>
  </link>

  <!-- ================================== leg ================================== -->
  <xacro:macro name="leg" params="prefix sx sy">

    <joint name="${prefix}_hip_joint" type="revolute">
      <parent link="base"/>
      <child link="${prefix}_hip"/>
      <origin rpy="0 0 0" xyz="${sx*hip_x} ${sy*hip_y} 0"/>
      <axis xyz="1 0 0"/>
      <limit effort="${hip_effort}" velocity="${hip_velocity}" lower="${hip_lower}" upper="${hip_upper}"/>
      <dynamics damping="0" friction="0"/>
    </joint>
    <!-- hip: the hip motor housing; no collision, as in the reference -->
    <link name="${prefix}_hip">
      <xacro:mirrored_inertial sx="${sx}" sy="${sy}" mass="${hip_mass}" com="${hip_com}" inertia="${hip_inertia}"/>
      <visual>
        <origin rpy="${half_pi} 0 0" xyz="0 ${sy*0.5*thigh_y} 0"/>
        <geometry><cylinder radius="${hip_vis_radius}" length="${hip_vis_length}"/></geometry>
        <material name="black"/>
      </visual>
    </link>

    <joint name="${prefix}_thigh_joint" type="revolute">
      <parent link="${prefix}_hip"/>
      <child link="${prefix}_thigh"/>
      <origin rpy="0 0 0" xyz="0 ${sy*thigh_y} 0"/>
      <axis xyz="0 1 0"/>
      <limit effort="${leg_effort}" velocity="${leg_velocity}" lower="${thigh_lower}" upper="${thigh_upper}"/>
      <dynamics damping="0" friction="0"/>
    </joint>
    <link name="${prefix}_thigh">
      <xacro:mirrored_inertial sx="1" sy="${sy}" mass="${thigh_mass}" com="${thigh_com}" inertia="${thigh_inertia}"/>
      <visual>
        <origin rpy="0 0 0" xyz="0 0 ${-0.5*thigh_length}"/>
        <geometry><box size="${thigh_box}"/></geometry>
        <material name="a1_grey"/>
      </visual>
      <collision>
        <origin rpy="0 0 0" xyz="0 0 ${-0.5*thigh_length}"/>
        <geometry><box size="${thigh_box}"/></geometry>
      </collision>
    </link>

    <joint name="${prefix}_calf_joint" type="revolute">
      <parent link="${prefix}_thigh"/>
      <child link="${prefix}_calf"/>
      <origin rpy="0 0 0" xyz="0 0 ${-thigh_length}"/>
      <axis xyz="0 1 0"/>
      <limit effort="${leg_effort}" velocity="${leg_velocity}" lower="${calf_lower}" upper="${calf_upper}"/>
      <dynamics damping="0" friction="0"/>
    </joint>
    <link name="${prefix}_calf">
      <xacro:mirrored_inertial sx="1" sy="${sy}" mass="${calf_mass}" com="${calf_com}" inertia="${calf_inertia}"/>
      <visual>
        <origin rpy="0 0 0" xyz="0 0 ${-0.5*calf_length}"/>
        <geometry><box size="${calf_box}"/></geometry>
        <material name="a1_dark"/>
      </visual>
      <collision>
        <origin rpy="0 0 0" xyz="0 0 ${-0.5*calf_length}"/>
        <geometry><box size="${calf_box}"/></geometry>
      </collision>
    </link>

    <!-- foot: rigid on the calf, kept as its own body for the contact -->
    <joint name="${prefix}_foot_fixed" type="fixed">
      <parent link="${prefix}_calf"/>
      <child link="${prefix}_foot"/>
      <origin rpy="0 0 0" xyz="0 0 ${-calf_length}"/>
    </joint>
    <link name="${prefix}_foot">
      <xacro:mirrored_inertial sx="1" sy="1" mass="${foot_mass}" com="${foot_com}" inertia="${foot_inertia}"/>
      <visual>
        <origin rpy="0 0 0" xyz="0 0 0"/>
        <geometry><sphere radius="${foot_radius}"/></geometry>
        <material name="black"/>
      </visual>
      <collision>
        <origin rpy="0 0 0" xyz="0 0 0"/>
        <geometry><sphere radius="${foot_radius}"/></geometry>
      </collision>
    </link>
  </xacro:macro>

  <xacro:leg prefix="FL" sx="1"  sy="1"/>
  <xacro:leg prefix="FR" sx="1"  sy="-1"/>
  <xacro:leg prefix="RL" sx="-1" sy="1"/>
  <xacro:leg prefix="RR" sx="-1" sy="-1"/>

</robot>
