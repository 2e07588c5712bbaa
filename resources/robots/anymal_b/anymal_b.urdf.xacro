<?xml version="1.0"?>
<!--
  ANYmal B, simplified rigid-body description (primitives only, no meshes).

  One link per rigid body that moves on its own: base + 4 x (HIP, THIGH, SHANK, FOOT).
  Every link frame is parallel to the base frame at zero joint angles and sits on the joint it
  hangs from: HAA turns about +x, HFE and KFE about +y.
  Numbers read off the public ANYmal B description shipped with legged_gym (BSD-3, ANYbotics);
  see README.md.

  Leg macro signs: sx = +1 front / -1 hind, sy = +1 left / -1 right. Leg numbers are written for
  the left-front (LF) leg and mirrored.
-->
<robot name="anymal_b" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <xacro:include filename="../common/inertial.xacro"/>

  <!-- ============================ actuators / limits ============================ -->
  <xacro:property name="joint_effort"   value="80.0"/>   <!-- N m   -->
  <xacro:property name="joint_velocity" value="20.0"/>   <!-- rad/s -->
  <!-- The reference's +-9.42 rad (3 pi) is no real range; these are ANYmal C's (our choice). -->
  <xacro:property name="haa_lower" value="-0.72"/>
  <xacro:property name="haa_upper" value="0.72"/>
  <xacro:property name="hfe_lower" value="-1.5"/>
  <xacro:property name="hfe_upper" value="1.5"/>
  <xacro:property name="kfe_lower" value="-2.5"/>
  <xacro:property name="kfe_upper" value="2.5"/>

  <!-- ========================== kinematics (LF leg, m) ========================== -->
  <xacro:property name="haa_x" value="0.277"/>      <!-- base -> HAA -->
  <xacro:property name="haa_y" value="0.116"/>
  <xacro:property name="hfe_x" value="0.0635"/>     <!-- HAA -> HFE (in HIP frame) -->
  <xacro:property name="hfe_y" value="0.041"/>
  <xacro:property name="kfe_y" value="0.109"/>      <!-- HFE -> KFE (in THIGH frame) -->
  <xacro:property name="kfe_z" value="-0.25"/>
  <xacro:property name="foot_x" value="0.1"/>       <!-- KFE -> foot frame (in SHANK frame) -->
  <xacro:property name="foot_y" value="-0.02"/>
  <xacro:property name="foot_z" value="-0.32125"/>

  <!-- ===================== mass properties (LF leg; SHANK merged) ===================== -->
  <!-- com = [x, y, z] in the link frame; inertia = [ixx, ixy, ixz, iyy, iyz, izz] about the com (kg m^2) -->
  <xacro:property name="base_mass"    value="16.793507758"/>
  <xacro:property name="base_com"     value="${[-0.001960558279, -0.001413217745, 0.050207125344]}"/>
  <xacro:property name="base_inertia" value="${[0.217391101503, -0.00132873239126, -0.00228200226173, 0.639432546734, -0.00138078263145, 0.62414077654]}"/>

  <xacro:property name="hip_mass"    value="1.42462064"/>
  <xacro:property name="hip_com"     value="${[0.064516258147, -0.003787101702, -0.000152184388]}"/>
  <xacro:property name="hip_inertia" value="${[0.00243023349564, -1.53023971e-05, -2.1819095354e-05, 0.00230257239103, 2.6473021273e-05, 0.0019806759227]}"/>

  <xacro:property name="thigh_mass"    value="1.634976467"/>
  <xacro:property name="thigh_com"     value="${[-0.003897968082, 0.054226618537, -0.214583373795]}"/>
  <xacro:property name="thigh_inertia" value="${[0.0120367944369, 6.762065206e-05, 0.000287806340448, 0.0120643637939, -0.00140610131218, 0.00249422574881]}"/>

  <!-- SHANK: the reference's SHANK and the ADAPTER (the shank tube) rigid on it -->
  <xacro:property name="shank_mass"    value="0.347375069"/>
  <xacro:property name="shank_com"     value="${[0.058733, -0.010824, -0.098064]}"/>
  <xacro:property name="shank_inertia" value="${[6.858134e-03, 3.222903e-05, 1.428686e-03, 7.704314e-03, -3.162372e-04, 1.019423e-03]}"/>

  <xacro:property name="foot_mass"    value="0.05"/>
  <xacro:property name="foot_com"     value="${[0.0, 0.0, 0.02325]}"/>
  <xacro:property name="foot_inertia" value="${[0.001, -2.63048e-07, 6.815581e-06, 0.001, -6.815583e-06, 8.319196e-06]}"/>

  <!-- ========================= collision primitives (m) ========================= -->
  <xacro:property name="base_box" value="0.531 0.27 0.24"/>
  <xacro:property name="base_box_z" value="0.08"/>
  <!-- KFE drive on the THIGH, axis along y, centre 0.04 m inboard of the KFE -->
  <xacro:property name="kfe_drive_radius" value="0.06"/>
  <xacro:property name="kfe_drive_length" value="0.12"/>
  <xacro:property name="kfe_drive_y" value="0.069"/>
  <!-- shank tube (the adapter) on the SHANK, axis along z; centre relative to the KFE -->
  <xacro:property name="tube_radius" value="0.015"/>
  <xacro:property name="tube_length" value="0.25"/>
  <xacro:property name="tube_z" value="-0.160625"/>
  <!-- foot sphere, centre above the foot frame -->
  <xacro:property name="foot_radius" value="0.031"/>
  <xacro:property name="foot_sphere_z" value="0.02325"/>

  <!-- ============================ visual-only sizes ============================ -->
  <xacro:property name="drive_radius" value="0.055"/>
  <xacro:property name="drive_length" value="0.1"/>
  <xacro:property name="thigh_vis_radius" value="0.03"/>
  <xacro:property name="half_pi" value="${pi/2}"/>

  <material name="anymal_grey"><color rgba="0.7 0.7 0.7 1"/></material>
  <material name="dark_grey"><color rgba="0.25 0.25 0.27 1"/></material>
  <material name="black"><color rgba="0.08 0.08 0.08 1"/></material>

  <!-- ================================== base ================================== -->
  <link name="base">
    <xacro:mirrored_inertial sx="1" sy="1" mass="${base_mass}" com="${base_com}" inertia="${base_inertia}"/>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 ${base_box_z}"/>
      <geometry><box size="${base_box}"/></geometry>
      <material name="anymal_grey"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 ${base_box_z}"/>
      <geometry><box size="${base_box}"/></geometry>
    </collision>
  </link>

  <!-- ================================== leg ================================== -->
  <xacro:macro name="leg" params="prefix sx sy">

    <joint name="${prefix}_HAA" type="revolute">
      <parent link="base"/>
      <child link="${prefix}_HIP"/>
      <origin rpy="0 0 0" xyz="${sx*haa_x} ${sy*haa_y} 0"/>
      <axis xyz="1 0 0"/>
      <limit effort="${joint_effort}" velocity="${joint_velocity}" lower="${haa_lower}" upper="${haa_upper}"/>
      <dynamics damping="0" friction="0"/>
    </joint>
    <!-- HIP: no collision, as in the reference -->
    <link name="${prefix}_HIP">
      <xacro:mirrored_inertial sx="${sx}" sy="${sy}" mass="${hip_mass}" com="${hip_com}" inertia="${hip_inertia}"/>
      <visual>
        <origin rpy="0 ${half_pi} 0" xyz="${sx*0.5*drive_length} 0 0"/>
        <geometry><cylinder radius="${drive_radius}" length="${drive_length}"/></geometry>
        <material name="black"/>
      </visual>
      <visual>
        <origin rpy="${half_pi} 0 0" xyz="${sx*hfe_x} ${sy*(hfe_y - 0.5*drive_length)} 0"/>
        <geometry><cylinder radius="${drive_radius}" length="${drive_length}"/></geometry>
        <material name="black"/>
      </visual>
    </link>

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
      <visual>
        <origin rpy="0 0 0" xyz="0 ${sy*kfe_drive_y} ${0.5*kfe_z}"/>
        <geometry><cylinder radius="${thigh_vis_radius}" length="${-kfe_z}"/></geometry>
        <material name="anymal_grey"/>
      </visual>
      <visual>
        <origin rpy="${half_pi} 0 0" xyz="0 ${sy*kfe_drive_y} ${kfe_z}"/>
        <geometry><cylinder radius="${kfe_drive_radius}" length="${kfe_drive_length}"/></geometry>
        <material name="black"/>
      </visual>
      <collision>
        <origin rpy="${half_pi} 0 0" xyz="0 ${sy*kfe_drive_y} ${kfe_z}"/>
        <geometry><cylinder radius="${kfe_drive_radius}" length="${kfe_drive_length}"/></geometry>
      </collision>
    </link>

    <joint name="${prefix}_KFE" type="revolute">
      <parent link="${prefix}_THIGH"/>
      <child link="${prefix}_SHANK"/>
      <origin rpy="0 0 0" xyz="0 ${sy*kfe_y} ${kfe_z}"/>
      <axis xyz="0 1 0"/>
      <limit effort="${joint_effort}" velocity="${joint_velocity}" lower="${kfe_lower}" upper="${kfe_upper}"/>
      <dynamics damping="0" friction="0"/>
    </joint>
    <!-- SHANK: the KFE output and the shank tube down to the foot -->
    <link name="${prefix}_SHANK">
      <xacro:mirrored_inertial sx="${sx}" sy="${sy}" mass="${shank_mass}" com="${shank_com}" inertia="${shank_inertia}"/>
      <visual>
        <origin rpy="0 0 0" xyz="${sx*foot_x} ${sy*foot_y} ${tube_z}"/>
        <geometry><cylinder radius="${tube_radius}" length="${tube_length}"/></geometry>
        <material name="dark_grey"/>
      </visual>
      <collision>
        <origin rpy="0 0 0" xyz="${sx*foot_x} ${sy*foot_y} ${tube_z}"/>
        <geometry><cylinder radius="${tube_radius}" length="${tube_length}"/></geometry>
      </collision>
    </link>

    <!-- FOOT: rigid on the SHANK, kept as its own body for the contact -->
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
