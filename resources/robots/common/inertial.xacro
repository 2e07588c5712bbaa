<?xml version="1.0"?>
<!--
  Macros shared by the robot descriptions (xacro:include filename="../common/inertial.xacro").

  mirrored_inertial: an <inertial> block written once for one leg (com = [x, y, z],
  inertia = [ixx, ixy, ixz, iyy, iyz, izz] about the com, in a link frame parallel to the base)
  and mirrored onto another leg by sx (x -> sx x) and sy (y -> sy y).
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="mirrored_inertial" params="sx sy mass com inertia">
    <inertial>
      <origin rpy="0 0 0" xyz="${sx*com[0]} ${sy*com[1]} ${com[2]}"/>
      <mass value="${mass}"/>
      <inertia ixx="${inertia[0]}" ixy="${sx*sy*inertia[1]}" ixz="${sx*inertia[2]}"
               iyy="${inertia[3]}" iyz="${sy*inertia[4]}" izz="${inertia[5]}"/>
    </inertial>
  </xacro:macro>
</robot>
