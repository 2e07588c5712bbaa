<?xml version="1.0"?>
<!--
  ANYmal C, simplified rigid-body description (primitives only, no meshes).

  One link per rigid body that moves on its own: base + 4 x (HIP, THIGH, SHANK, FOOT).
  All link frames are parallel to the base frame at zero joint angles and sit on the
  joint they hang from, so every joint axis is simply +x (HAA) or +y (HFE, KFE).
  Mass properties were read off the public ANYmal C description shipped with legged_gym
  (BSD-3, ANYbotics) and merged per rigid link by a script; see README.md.

  Sign parameters of the leg macro: sx = +1 front / -1 hind, sy = +1 left / -1 right.
  All leg numbers below are written for the left-front (LF) leg and mirrored.
-->
<robot name="anymal_c" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <!-- ============================ actuators / limits ============================ -->
  <xacro:property name="joint_effort"   value="80.0"/>   <!-- N m   -->
  <xacro:property name="joint_velocity" value="20.0"/>   <!-- rad/s -->
  <!-- The reference file has no position limits; these ranges are our choice. -->
  <xacro:property name="haa_lower" value="-0.72"/>
  <xacro:property name="haa_upper" value="0.72"/>
  <xacro:property name="hfe_lower" value="-1.5"/>
  <xacro:property name="hfe_upper" value="1.5"/>
  <xacro:property name="kfe_lower" value="-2.5"/>
  <xacro:property name="kfe_upper" value="2.5"/>

  <!-- ========================== kinematics (LF leg, m) ========================== -->
  <!-- base -> HAA -->
  <xacro:property name="haa_x" value="0.2999"/>
  <xacro:property name="haa_y" value="0.104"/>
  <!-- HAA -> HFE (in HIP frame) -->
  <xacro:property name="hfe_x" value="0.0599"/>
  <xacro:property name="hfe_y" value="0.08381"/>
  <!-- HFE -> KFE (in THIGH frame) -->
  <xacro:property name="kfe_y" value="0.1003"/>
  <xacro:property name="kfe_z" value="-0.285"/>
  <!-- KFE -> foot frame (in SHANK frame) -->
  <xacro:property name="foot_x" value="0.08795"/>
  <xacro:property name="foot_y" value="0.01305"/>
  <xacro:property name="foot_z" value="-0.33797"/>

  <!-- ===================== mass properties (merged, LF leg) ===================== -->
  <!-- Frames: our link frames (parallel to base, origin on the parent joint).
       Inertia about the COM. Leg values are the mirror-average of the four legs. -->
  <!-- com = [x, y, z]; inertia = [ixx, ixy, ixz, iyy, iyz, izz] (kg m^2) -->
  <xacro:property name="base_mass"    value="26.37317"/>
  <xacro:property name="base_com"     value="${[-0.017794, -0.000178, 0.008504]}"/>
  <xacro:property name="base_inertia" value="${[2.167117e-01, 9.223811e-03, 5.893319e-02, 1.785162e+00, -1.637780e-04, 1.833699e+00]}"/>

  <xacro:property name="hip_mass"    value="2.781"/>
  <xacro:property name="hip_com"     value="${[0.056712, 0.017394, -0.000461]}"/>
  <xacro:property name="hip_inertia" value="${[3.295526e-03, 2.475364e-07, 1.045774e-06, 4.939210e-03, 1.358089e-04, 5.833864e-03]}"/>

  <xacro:property name="thigh_mass"    value="3.071"/>
  <xacro:property name="thigh_com"     value="${[0.0, 0.030815, -0.245696]}"/>
  <xacro:property name="thigh_inertia" value="${[2.990405e-02, 5.200000e-08, 1.015700e-05, 2.956379e-02, 4.142426e-03, 4.861085e-03]}"/>

  <xacro:property name="shank_mass"    value="0.33842"/>
  <xacro:property name="shank_com"     value="${[0.034528, 0.006860, 0.000977]}"/>
  <xacro:property name="shank_inertia" value="${[3.285282e-04, 2.118806e-05, 1.336036e-05, 1.111938e-03, 6.928752e-08, 8.961281e-04]}"/>

  <xacro:property name="foot_mass"    value="0.25"/>
  <xacro:property name="foot_com"     value="${[0.00948, -0.00948, 0.1468]}"/>
  <xacro:property name="foot_inertia" value="${[3.171741e-03, 2.630480e-06, 6.815581e-05, 3.171741e-03, 6.815583e-05, 8.319196e-05]}"/>

  <!-- ========================= collision primitives (m) ========================= -->
  <xacro:property name="base_cyl_radius" value="0.1"/>
  <xacro:property name="base_cyl_length" value="0.75"/>
  <!-- KFE drive on the THIGH, axis along y, centre 0.07 m inboard of the KFE -->
  <xacro:property name="kfe_drive_radius" value="0.06"/>
  <xacro:property name="kfe_drive_length" value="0.08"/>
  <xacro:property name="kfe_drive_inset" value="0.07"/>
  <!-- shank tube on the SHANK, axis along z, centre relative to the KFE -->
  <xacro:property name="shank_cyl_radius" value="0.0175"/>
  <xacro:property name="shank_cyl_length" value="0.2"/>
  <xacro:property name="shank_cyl_x" value="0.1"/>
  <xacro:property name="shank_cyl_y" value="0.01"/>
  <xacro:property name="shank_cyl_z" value="-0.2"/>
  <!-- foot sphere, centre above the foot frame -->
  <xacro:property name="foot_radius" value="0.03"/>
  <xacro:property name="foot_sphere_z" value="0.0225"/>

  <!-- ============================ visual-only sizes ============================ -->
  <xacro:property name="body_box_x" value="0.55"/>
  <xacro:property name="body_box_y" value="0.25"/>
  <xacro:property name="body_box_z" value="0.18"/>
  <xacro:property name="drive_radius" value="0.055"/>
  <xacro:property name="drive_length" value="0.1"/>
  <xacro:property name="thigh_vis_radius" value="0.03"/>
  <xacro:property name="shank_vis_radius" value="0.02"/>

  <xacro:property name="half_pi" value="${pi/2}"/>

  <material name="anymal_red"><color rgba="0.75 0.15 0.10 1"/></material>
  <material name="dark_grey"><color rgba="0.25 0.25 0.27 1"/></material>
  <material name="light_grey"><color rgba="0.65 0.65 0.68 1"/></material>
  <material name="black"><color rgba="0.08 0.08 0.08 1"/></material>

  <!-- mirrored_inertial: one leg's mass properties mirrored by (sx, sy) -->
  <xacro:include filename="../common/inertial.xacro"/>

  <!-- ================================== base ================================== -->
  <link name="base">
    <xacro:mirrored_inertial sx="1" sy="1" mass="${base_mass}" com="${base_com}" inertia="${base_inertia}"/>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="${body_box_x} ${body_box_y} ${body_box_z}"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <origin rpy="0 ${half_pi} 0" xyz="0 0 0"/>
      <geometry><cylinder radius="${base_cyl_radius}" length="${base_cyl_length}"/></geometry>
      <material name="anymal_red"/>
    </visual>
    <collision>
      <origin rpy="0 ${half_pi} 0" xyz="0 0 0"/>
      <geometry><cylinder radius="${base_cyl_radius}" length="${base_cyl_length}"/></geometry>
    </collision>
  </link>

  <!-- ================================== leg ================================== -->
  <xacro:macro name="leg" params="prefix sx sy">

    <!-- HIP: HAA output up to the HFE drive (carries the HFE drive's mass). -->
    <joint name="${prefix}_HAA" type="revolute">
      <parent link="base"/>
      <child link="${prefix}_HIP"/>
      <origin rpy="0 0 0" xyz="${sx*haa_x} ${sy*haa_y} 0"/>
      <axis xyz="1 0 0"/>
      <limit effort="${joint_effort}" velocity="${joint_velocity}" lower="${haa_lower}" upper="${haa_upper}"/>
      <dynamics damping="0" friction="0"/>
    </joint>
    <link name="${prefix}_HIP">
      <xacro:mirrored_inertial sx="${sx}" sy="${sy}" mass="${hip_mass}" com="${hip_com}" inertia="${hip_inertia}"/>
      <!-- HAA drive housing (coaxial with the joint) -->
      <visual>
        <origin rpy="0 ${half_pi} 0" xyz="${-sx*0.5*drive_length} 0 0"/>
        <geometry><cylinder radius="${drive_radius}" length="${drive_length}"/></geometry>
        <material name="black"/>
      </visual>
      <!-- HFE drive housing -->
      <visual>
        <origin rpy="${half_pi} 0 0" xyz="${sx*hfe_x} ${sy*(hfe_y - 0.5*drive_length)} 0"/>
        <geometry><cylinder radius="${drive_radius}" length="${drive_length}"/></geometry>
        <material name="black"/>
      </visual>
    </link>

    <!-- THIGH: HFE output down to the KFE drive (carries the KFE drive's mass). -->
    <joint name="${prefix}_HFE" type="revolute">
      <parent link="${prefix}_HIP"/>
      <child link="${prefix}_THIGH"/>
      <origin rpy="0 0 0" xyz="${sx*hfe_x} ${sy*hfe_y} 0"/>
      <axis xyz="0 1 0"/>
      <limit effort="${joint_effort}" velocity="${joint_velocity}" lower="${hfe_lower}" upper="${hfe_upper}"/>
      <dynamics damping="0" friction="0"/>
    </joint>
    <link name="${prefix}_THIGH">
      <xacro:mirrored_inertial sx="${sx}" sy="${sy}" mass="${thigh_mass}" com="${thigh_com}" inertia="${thigh_inertia}"/>
      <!-- thigh beam from the HFE to the KFE -->
      <xacro:property name="thigh_len" value="${sqrt(kfe_y**2 + kfe_z**2)}"/>
      <visual>
        <origin rpy="${sy*asin(kfe_y/thigh_len)} 0 0" xyz="0 ${0.5*sy*kfe_y} ${0.5*kfe_z}"/>
        <geometry><cylinder radius="${thigh_vis_radius}" length="${thigh_len}"/></geometry>
        <material name="anymal_red"/>
      </visual>
      <visual>
        <origin rpy="${half_pi} 0 0" xyz="0 ${sy*(kfe_y - kfe_drive_inset)} ${kfe_z}"/>
        <geometry><cylinder radius="${kfe_drive_radius}" length="${kfe_drive_length}"/></geometry>
        <material name="black"/>
      </visual>
      <collision>
        <origin rpy="${half_pi} 0 0" xyz="0 ${sy*(kfe_y - kfe_drive_inset)} ${kfe_z}"/>
        <geometry><cylinder radius="${kfe_drive_radius}" length="${kfe_drive_length}"/></geometry>
      </collision>
    </link>

    <!-- SHANK: KFE output (shank adapter). -->
    <joint name="${prefix}_KFE" type="revolute">
      <parent link="${prefix}_THIGH"/>
      <child link="${prefix}_SHANK"/>
      <origin rpy="0 0 0" xyz="0 ${sy*kfe_y} ${kfe_z}"/>
      <axis xyz="0 1 0"/>
      <limit effort="${joint_effort}" velocity="${joint_velocity}" lower="${kfe_lower}" upper="${kfe_upper}"/>
      <dynamics damping="0" friction="0"/>
    </joint>
    <link name="${prefix}_SHANK">
      <xacro:mirrored_inertial sx="${sx}" sy="${sy}" mass="${shank_mass}" com="${shank_com}" inertia="${shank_inertia}"/>
      <!-- shank beam from the KFE to the foot frame; z axis tilted onto that line -->
      <xacro:property name="shank_len" value="${sqrt(foot_x**2 + foot_y**2 + foot_z**2)}"/>
      <visual>
        <origin rpy="${sy*asin(foot_y/shank_len)} ${atan2(-sx*foot_x, -foot_z)} 0"
                xyz="${0.5*sx*foot_x} ${0.5*sy*foot_y} ${0.5*foot_z}"/>
        <geometry><cylinder radius="${shank_vis_radius}" length="${shank_len}"/></geometry>
        <material name="light_grey"/>
      </visual>
      <visual>
        <origin rpy="0 0 0" xyz="${sx*shank_cyl_x} ${sy*shank_cyl_y} ${shank_cyl_z}"/>
        <geometry><cylinder radius="${shank_cyl_radius}" length="${shank_cyl_length}"/></geometry>
        <material name="light_grey"/>
      </visual>
      <collision>
        <origin rpy="0 0 0" xyz="${sx*shank_cyl_x} ${sy*shank_cyl_y} ${shank_cyl_z}"/>
        <geometry><cylinder radius="${shank_cyl_radius}" length="${shank_cyl_length}"/></geometry>
      </collision>
    </link>

    <!-- FOOT: lower shank tube + foot; its frame is the contact/foot frame. -->
    <joint name="${prefix}_SHANK_TO_FOOT" type="fixed">
      <parent link="${prefix}_SHANK"/>
      <child link="${prefix}_FOOT"/>
      <origin rpy="0 0 0" xyz="${sx*foot_x} ${sy*foot_y} ${foot_z}"/>
    </joint>
    <link name="${prefix}_FOOT">
      <xacro:mirrored_inertial sx="${sx}" sy="${sy}" mass="${foot_mass}" com="${foot_com}" inertia="${foot_inertia}"/>
      <visual>
        <origin rpy="0 0 0" xyz="0 0 ${foot_sphere_z}"/>
        <geometry><sphere radius="${foot_radius}"/></geometry>
        <material name="black"/>
      </visual>
      <collision>
        <origin rpy="0 0 0" xyz="0 0 ${foot_sphere_z}"/>
        <geometry><sphere radius="${foot_radius}"/></geometry>
      </collision>
    </link>
  </xacro:macro>

  <xacro:leg prefix="LF" sx="1"  sy="1"/>
  <xacro:leg prefix="RF" sx="1"  sy="-1"/>
  <xacro:leg prefix="LH" sx="-1" sy="1"/>
  <xacro:leg prefix="RH" sx="-1" sy="-1"/>

</robot>
