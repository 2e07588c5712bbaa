<?xml version="1.0"?>
<!--
  Cassie (Agility Robotics), simplified rigid-body description (primitives only, no meshes).

  Serial legs, as legged_gym models Cassie: the achilles rod, heel spring and shin spring
  closed chains are left out and the tarsus (ankle_joint) is driven like the other five joints.

  pelvis + 2 x (abduction, hip, thigh, shin, tarsus, toe), 12 revolute joints. Every link frame
  is parallel to the pelvis frame at zero joint angles (legs hanging straight down) and sits on
  the joint it hangs from: hip_abduction turns about +x, hip_rotation about +z, and the four
  pitch joints (hip_flexion, thigh_joint = knee, ankle_joint, toe_joint) about -y, as in the
  reference, so legged_gym's default angles mean the same here.
  Numbers read off the public Cassie description shipped with legged_gym (MIT, Jenna Reher);
  see README.md.

  Leg macro sign: sy = +1 left / -1 right. Leg numbers are written for the left leg and mirrored.
-->
<robot name="cassie" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <xacro:include filename="../common/inertial.xacro"/>

  <!-- ============================ actuators / limits ============================ -->
  <xacro:property name="hip_effort" value="112.0"/>        <!-- N m, abduction and rotation -->
  <xacro:property name="hip_velocity" value="20.1475"/>    <!-- rad/s -->
  <xacro:property name="pitch_effort" value="195.0"/>      <!-- N m, flexion, knee, ankle -->
  <xacro:property name="pitch_velocity" value="20.5085"/>  <!-- rad/s -->
  <xacro:property name="toe_effort" value="45.0"/>         <!-- N m -->
  <xacro:property name="toe_velocity" value="20.5192"/>    <!-- rad/s -->
  <!-- abduction: 0.3927 rad outward, 0.2618 rad inward (the range mirrors with the leg) -->
  <xacro:property name="abduction_out" value="0.3927"/>
  <xacro:property name="abduction_in" value="0.2618"/>
  <xacro:property name="rotation_limit" value="0.3927"/>
  <xacro:property name="flexion_lower" value="-0.8727"/>
  <xacro:property name="flexion_upper" value="1.3963"/>
  <xacro:property name="knee_lower" value="-2.8623"/>
  <xacro:property name="knee_upper" value="-0.6458"/>
  <xacro:property name="ankle_lower" value="0.6458"/>
  <xacro:property name="ankle_upper" value="2.8623"/>
  <xacro:property name="toe_lower" value="-2.4435"/>
  <xacro:property name="toe_upper" value="-0.5236"/>

  <!-- ========================= kinematics (left leg, m) ========================= -->
  <xacro:property name="abduction_x" value="-0.049"/>   <!-- pelvis -> hip_abduction -->
  <xacro:property name="abduction_y" value="0.135"/>
  <xacro:property name="rotation_z" value="-0.09"/>     <!-- hip_abduction -> hip_rotation (hip_flexion is there too) -->
  <xacro:property name="knee_y" value="-0.0045"/>       <!-- hip_flexion -> thigh_joint (the knee) -->
  <xacro:property name="knee_z" value="-0.12"/>
  <xacro:property name="ankle_x" value="0.02"/>         <!-- knee -> ankle_joint -->
  <xacro:property name="ankle_z" value="-0.4348"/>
  <xacro:property name="toe_x" value="-0.04"/>          <!-- ankle -> toe_joint -->
  <xacro:property name="toe_z" value="-0.408"/>

  <!-- ==================== mass properties (left leg; pelvis merged) ==================== -->
  <!-- com = [x, y, z] in the link frame; inertia = [ixx, ixy, ixz, iyy, iyz, izz] about the com (kg m^2) -->
  <xacro:property name="pelvis_mass"    value="10.43"/>
  <xacro:property name="pelvis_com"     value="${[0.051002, 0.0, 0.027633]}"/>
  <xacro:property name="pelvis_inertia" value="${[9.483323e-02, 1.69e-04, 1.524986e-02, 8.473182e-02, 5.16e-04, 1.130986e-01]}"/>

  <xacro:property name="abduction_mass"    value="1.82"/>
  <xacro:property name="abduction_com"     value="${[0.0257, 0.0001, 0.0179]}"/>
  <xacro:property name="abduction_inertia" value="${[2.72e-03, 7.03e-07, 1.53e-06, 5.59e-03, 2.61e-06, 4.64e-03]}"/>

  <xacro:property name="hip_mass"    value="1.17"/>
  <xacro:property name="hip_com"     value="${[0.0, 0.0, 0.0557]}"/>
  <xacro:property name="hip_inertia" value="${[6.08e-03, 4.0e-08, -2.46e-07, 6.44e-03, -6.25e-07, 8.42e-04]}"/>

  <xacro:property name="thigh_mass"    value="5.52"/>
  <xacro:property name="thigh_com"     value="${[0.0001, 0.0358, -0.0598]}"/>
  <xacro:property name="thigh_inertia" value="${[5.63e-02, 1.93e-05, -2.84e-04, 4.98e-02, -1.17e-02, 1.8e-02]}"/>

  <xacro:property name="shin_mass"    value="0.577"/>
  <xacro:property name="shin_com"     value="${[0.0012, -0.0002, -0.1834]}"/>
  <xacro:property name="shin_inertia" value="${[3.41e-02, -2.65e-07, -3.34e-04, 3.41e-02, -1.94e-07, 3.6e-04]}"/>

  <xacro:property name="tarsus_mass"    value="0.782"/>
  <xacro:property name="tarsus_com"     value="${[-0.0306, 0.0013, -0.1105]}"/>
  <xacro:property name="tarsus_inertia" value="${[2.31e-02, -3.62e-05, 2.88e-03, 2.39e-02, -6.33e-05, 1.13e-03]}"/>

  <xacro:property name="toe_mass"    value="0.15"/>
  <xacro:property name="toe_com"     value="${[0.0275, 0.0001, -0.0047]}"/>
  <xacro:property name="toe_inertia" value="${[1.71e-04, -1.72e-07, 9.86e-05, 1.0449e-02, -1.46e-06, 2.87e-04]}"/>

  <!-- ========================= collision primitives (m) ========================= -->
  <xacro:property name="pelvis_radius" value="0.25"/>
  <!-- shin and tarsus capsules between their joints; the tarsus one stops short of the toe joint -->
  <xacro:property name="shin_radius" value="0.025"/>
  <xacro:property name="tarsus_radius" value="0.02"/>
  <xacro:property name="tarsus_capsule_end" value="0.75"/>  <!-- share of the ankle -> toe joint line -->
  <!-- foot: two spheres, heel and tip of the reference's toe cylinder (0.125 m long, r 0.02), which
       lies in the x-z plane through (0.03, 0, -0.03) at 0.72 rad from the vertical at zero angles -->
  <xacro:property name="foot_radius" value="0.02"/>
  <xacro:property name="foot_centre_x" value="0.03"/>
  <xacro:property name="foot_centre_z" value="-0.03"/>
  <xacro:property name="foot_half_length" value="0.0625"/>
  <xacro:property name="foot_tilt" value="0.72"/>

  <material name="cassie_dark"><color rgba="0.35 0.35 0.35 1"/></material>
  <material name="cassie_light"><color rgba="0.75 0.75 0.75 1"/></material>
  <material name="black"><color rgba="0.08 0.08 0.08 1"/></material>

  <!-- A capsule (visual and collision) from the link origin to (dx, 0, dz) times share. -->
  <xacro:macro name="rod" params="dx dz radius share:=1.0 material">
    <xacro:property name="length" value="${share*sqrt(dx**2 + dz**2)}"/>
    <visual>
      <origin rpy="0 ${atan2(-dx, -dz)} 0" xyz="${0.5*share*dx} 0 ${0.5*share*dz}"/>
      <geometry><capsule radius="${radius}" length="${length}"/></geometry>
      <material name="${material}"/>
    </visual>
    <collision>
      <origin rpy="0 ${atan2(-dx, -dz)} 0" xyz="${0.5*share*dx} 0 ${0.5*share*dz}"/>
      <geometry><capsule radius="${radius}" length="${length}"/></geometry>
    </collision>
  </xacro:macro>

  <!-- ================================= pelvis ================================= -->
  <!-- The reference's 0.1 kg base link (a dummy with a non-physical inertia) is merged in as a point mass. -->
  <link name="pelvis">
    <xacro:mirrored_inertial sx="1" sy="1" mass="${pelvis_mass}" com="${pelvis_com}" inertia="${pelvis_inertia}"/>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.2 0.24 0.2"/></geometry>
      <material name="cassie_dark"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><sphere radius="${pelvis_radius}"/></geometry>
    </collision>
  </link>

  <!-- ================================== leg ================================== -->
  <xacro:macro name="leg" params="side sy">

    <joint name="hip_abduction_${side}" type="revolute">
      <parent link="pelvis"/>
      <child link="${side}_abduction"/>
      <origin rpy="0 0 0" xyz="${abduction_x} ${sy*abduction_y} 0"/>
      <axis xyz="1 0 0"/>
      <limit effort="${hip_effort}" velocity="${hip_velocity}"
             lower="${-abduction_in if sy > 0 else -abduction_out}" upper="${abduction_out if sy > 0 else abduction_in}"/>
    </joint>
    <link name="${side}_abduction">
      <xacro:mirrored_inertial sx="1" sy="${sy}" mass="${abduction_mass}" com="${abduction_com}" inertia="${abduction_inertia}"/>
      <visual>
        <origin rpy="0 0 0" xyz="0 0 ${0.5*rotation_z}"/>
        <geometry><cylinder radius="0.04" length="${-rotation_z}"/></geometry>
        <material name="cassie_light"/>
      </visual>
    </link>

    <joint name="hip_rotation_${side}" type="revolute">
      <parent link="${side}_abduction"/>
      <child link="${side}_hip"/>
      <origin rpy="0 0 0" xyz="0 0 ${rotation_z}"/>
      <axis xyz="0 0 1"/>
      <limit effort="${hip_effort}" velocity="${hip_velocity}" lower="${-rotation_limit}" upper="${rotation_limit}"/>
    </joint>
    <link name="${side}_hip">
      <xacro:mirrored_inertial sx="1" sy="${sy}" mass="${hip_mass}" com="${hip_com}" inertia="${hip_inertia}"/>
      <visual>
        <origin rpy="${pi/2} 0 0" xyz="0 0 0"/>
        <geometry><cylinder radius="0.05" length="0.08"/></geometry>
        <material name="cassie_light"/>
      </visual>
    </link>

    <joint name="hip_flexion_${side}" type="revolute">
      <parent link="${side}_hip"/>
      <child link="${side}_thigh"/>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <axis xyz="0 -1 0"/>
      <limit effort="${pitch_effort}" velocity="${pitch_velocity}" lower="${flexion_lower}" upper="${flexion_upper}"/>
    </joint>
    <!-- thigh: the hip-flexion output down to the knee; inside the pelvis sphere's reach, no collision of its own -->
    <link name="${side}_thigh">
      <xacro:mirrored_inertial sx="1" sy="${sy}" mass="${thigh_mass}" com="${thigh_com}" inertia="${thigh_inertia}"/>
      <visual>
        <origin rpy="0 0 0" xyz="0 ${sy*0.5*knee_y} ${0.5*knee_z}"/>
        <geometry><capsule radius="0.05" length="${-knee_z}"/></geometry>
        <material name="cassie_light"/>
      </visual>
    </link>

    <joint name="thigh_joint_${side}" type="revolute">
      <parent link="${side}_thigh"/>
      <child link="${side}_shin"/>
      <origin rpy="0 0 0" xyz="0 ${sy*knee_y} ${knee_z}"/>
      <axis xyz="0 -1 0"/>
      <limit effort="${pitch_effort}" velocity="${pitch_velocity}" lower="${knee_lower}" upper="${knee_upper}"/>
    </joint>
    <link name="${side}_shin">
      <xacro:mirrored_inertial sx="1" sy="${sy}" mass="${shin_mass}" com="${shin_com}" inertia="${shin_inertia}"/>
      <xacro:rod dx="${ankle_x}" dz="${ankle_z}" radius="${shin_radius}" material="cassie_dark"/>
    </link>

    <joint name="ankle_joint_${side}" type="revolute">
      <parent link="${side}_shin"/>
      <child link="${side}_tarsus"/>
      <origin rpy="0 0 0" xyz="${ankle_x} 0 ${ankle_z}"/>
      <axis xyz="0 -1 0"/>
      <limit effort="${pitch_effort}" velocity="${pitch_velocity}" lower="${ankle_lower}" upper="${ankle_upper}"/>
    </joint>
    <link name="${side}_tarsus">
      <xacro:mirrored_inertial sx="1" sy="${sy}" mass="${tarsus_mass}" com="${tarsus_com}" inertia="${tarsus_inertia}"/>
      <xacro:rod dx="${toe_x}" dz="${toe_z}" radius="${tarsus_radius}" share="${tarsus_capsule_end}" material="cassie_dark"/>
    </link>

    <joint name="toe_joint_${side}" type="revolute">
      <parent link="${side}_tarsus"/>
      <child link="${side}_toe"/>
      <origin rpy="0 0 0" xyz="${toe_x} 0 ${toe_z}"/>
      <axis xyz="0 -1 0"/>
      <limit effort="${toe_effort}" velocity="${toe_velocity}" lower="${toe_lower}" upper="${toe_upper}"/>
    </joint>
    <link name="${side}_toe">
      <xacro:mirrored_inertial sx="1" sy="${sy}" mass="${toe_mass}" com="${toe_com}" inertia="${toe_inertia}"/>
      <visual>
        <origin rpy="0 ${foot_tilt} 0" xyz="${foot_centre_x} 0 ${foot_centre_z}"/>
        <geometry><capsule radius="${foot_radius}" length="${2*foot_half_length}"/></geometry>
        <material name="black"/>
      </visual>
      <xacro:macro name="foot_sphere" params="end">
        <collision>
          <origin rpy="0 0 0" xyz="${foot_centre_x + end*foot_half_length*sin(foot_tilt)} 0 ${foot_centre_z + end*foot_half_length*cos(foot_tilt)}"/>
          <geometry><sphere radius="${foot_radius}"/></geometry>
        </collision>
      </xacro:macro>
      <xacro:foot_sphere end="1"/>
      <xacro:foot_sphere end="-1"/>
    </link>
  </xacro:macro>

  <xacro:leg side="left" sy="1"/>
  <xacro:leg side="right" sy="-1"/>

</robot>
