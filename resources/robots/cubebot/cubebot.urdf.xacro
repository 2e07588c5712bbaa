<?xml version="1.0"?>
<!--
  CubeBot: a cube driven by six reaction (inertial) wheels, one per face.
  Our own description; dimensions, masses and inertia formulas follow the
  public CubeBot_IsaacGym model (MIT, Tbarkin121). See README.md.

  Frames: every link frame is parallel to the `body` frame. Each wheel's
  hinge axis is the OUTWARD normal of its face, and its inertia tensor is
  written diagonal in that frame with the spin inertia on the axis component.
-->
<robot name="cubebot" xmlns:xacro="http://ros.org/wiki/xacro">

  <!-- ===================== parameters ===================== -->
  <!-- body -->
  <xacro:property name="BodyLen"       value="0.3"/>
  <xacro:property name="BodyMass"      value="0.1"/>
  <xacro:property name="BodyI"         value="${BodyMass*BodyLen*BodyLen/6.0}"/>

  <!-- corner bumpers -->
  <xacro:property name="CornerMass"    value="0.01"/>
  <xacro:property name="CornerRadius"  value="0.03"/>
  <xacro:property name="CornerOffset"  value="${BodyLen/2.0}"/>
  <xacro:property name="CornerI"       value="${0.4*CornerMass*CornerRadius*CornerRadius}"/>

  <!-- reaction wheels: annulus r1 (outer) / r2 (inner), thickness h -->
  <xacro:property name="WheelMass"     value="0.25"/>
  <xacro:property name="WheelR1"       value="0.1"/>
  <xacro:property name="WheelR2"       value="0.08"/>
  <xacro:property name="WheelHeight"   value="0.01"/>
  <!-- wheel centre sits on the face centre (same as the reference model) -->
  <xacro:property name="WheelOffset"   value="${BodyLen/2.0}"/>
  <!-- spin axis: (1/2) m (r1^2 + r2^2); transverse: (1/12) m (3 (r1^2 + r2^2) + h^2) -->
  <xacro:property name="WheelISpin"    value="${0.5*WheelMass*(WheelR1*WheelR1 + WheelR2*WheelR2)}"/>
  <xacro:property name="WheelIPerp"    value="${WheelMass*(3.0*(WheelR1*WheelR1 + WheelR2*WheelR2) + WheelHeight*WheelHeight)/12.0}"/>

  <!-- visual-only wheel marker (its mass is lumped into the wheel link, at the wheel centre) -->
  <xacro:property name="MarkerMass"    value="0.01"/>
  <xacro:property name="MarkerSize"    value="${2.0*WheelHeight}"/>
  <xacro:property name="MarkerRadial"  value="${0.6*WheelR2}"/>
  <xacro:property name="WheelLinkMass" value="${WheelMass + MarkerMass}"/>

  <!-- wheel joint limits (continuous: no position range) -->
  <xacro:property name="WheelEffort"   value="2.0"/>
  <xacro:property name="WheelVelocity" value="200.0"/>
  <xacro:property name="WheelDamping"  value="0"/>
  <xacro:property name="WheelFriction" value="0"/>

  <!-- ===================== materials ===================== -->
  <material name="cube_blue">    <color rgba="0.02 0.12 0.66 0.8"/> </material>
  <material name="wheel_orange"> <color rgba="0.96 0.54 0.26 1"/>   </material>
  <material name="marker_black"> <color rgba="0.1 0.1 0.1 1"/>      </material>
  <material name="corner_purple"><color rgba="0.8 0.1 0.8 1"/>      </material>
  <material name="corner_yellow"><color rgba="0.95 0.77 0.0 1"/>    </material>

  <!-- ===================== macros ===================== -->
  <!--
    Reaction wheel on the face whose outward normal is sgn * e_ax.
      ax  : 'x' | 'y' | 'z'
      sgn : 1 | -1
  -->
  <xacro:macro name="wheel" params="name ax sgn">
    <link name="wheel_${name}">
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="${WheelLinkMass}"/>
        <inertia ixx="${WheelISpin if ax == 'x' else WheelIPerp}" ixy="0" ixz="0"
                 iyy="${WheelISpin if ax == 'y' else WheelIPerp}" iyz="0"
                 izz="${WheelISpin if ax == 'z' else WheelIPerp}"/>
      </inertial>
      <!-- annulus look: thin disc of the inner radius; cylinder z is turned onto the spin axis -->
      <visual>
        <origin xyz="0 0 0"
                rpy="${-pi/2 if ax == 'y' else 0} ${pi/2 if ax == 'x' else 0} 0"/>
        <geometry>
          <cylinder radius="${WheelR2}" length="${WheelHeight}"/>
        </geometry>
        <material name="wheel_orange"/>
      </visual>
      <!-- off-centre marker so the spin is visible; radial direction is the next axis (x->y->z->x) -->
      <visual>
        <origin xyz="${MarkerRadial if ax == 'z' else 0} ${MarkerRadial if ax == 'x' else 0} ${MarkerRadial if ax == 'y' else 0}"
                rpy="0 0 0"/>
        <geometry>
          <box size="${MarkerSize} ${MarkerSize} ${MarkerSize}"/>
        </geometry>
        <material name="marker_black"/>
      </visual>
      <!-- no collision: wheels are internal -->
    </link>
    <joint name="wheel_${name}_joint" type="continuous">
      <parent link="body"/>
      <child link="wheel_${name}"/>
      <origin xyz="${sgn*WheelOffset if ax == 'x' else 0} ${sgn*WheelOffset if ax == 'y' else 0} ${sgn*WheelOffset if ax == 'z' else 0}"
              rpy="0 0 0"/>
      <axis xyz="${sgn if ax == 'x' else 0} ${sgn if ax == 'y' else 0} ${sgn if ax == 'z' else 0}"/>
      <limit effort="${WheelEffort}" velocity="${WheelVelocity}"/>
      <dynamics damping="${WheelDamping}" friction="${WheelFriction}"/>
    </joint>
  </xacro:macro>

  <!-- Corner bumper at (sx, sy, sz) * CornerOffset, s* in {1, -1}. -->
  <xacro:macro name="corner" params="id sx sy sz material">
    <link name="corner_${id}">
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="${CornerMass}"/>
        <inertia ixx="${CornerI}" ixy="0" ixz="0" iyy="${CornerI}" iyz="0" izz="${CornerI}"/>
      </inertial>
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry> <sphere radius="${CornerRadius}"/> </geometry>
        <material name="${material}"/>
      </visual>
      <collision>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry> <sphere radius="${CornerRadius}"/> </geometry>
      </collision>
    </link>
    <joint name="corner_${id}_joint" type="fixed">
      <parent link="body"/>
      <child link="corner_${id}"/>
      <origin xyz="${sx*CornerOffset} ${sy*CornerOffset} ${sz*CornerOffset}" rpy="0 0 0"/>
    </joint>
  </xacro:macro>

  <!-- ===================== links ===================== -->
  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="${BodyMass}"/>
      <inertia ixx="${BodyI}" ixy="0" ixz="0" iyy="${BodyI}" iyz="0" izz="${BodyI}"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry> <box size="${BodyLen} ${BodyLen} ${BodyLen}"/> </geometry>
      <material name="cube_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry> <box size="${BodyLen} ${BodyLen} ${BodyLen}"/> </geometry>
    </collision>
  </link>

  <!-- six reaction wheels (hinge axis = outward face normal) -->
  <xacro:wheel name="px" ax="x" sgn="1"/>
  <xacro:wheel name="nx" ax="x" sgn="-1"/>
  <xacro:wheel name="py" ax="y" sgn="1"/>
  <xacro:wheel name="ny" ax="y" sgn="-1"/>
  <xacro:wheel name="pz" ax="z" sgn="1"/>
  <xacro:wheel name="nz" ax="z" sgn="-1"/>

  <!-- eight corner bumpers; corner_0 (+,+,+) is the one the reward tracks (yellow) -->
  <xacro:corner id="0" sx="1"  sy="1"  sz="1"  material="corner_yellow"/>
  <xacro:corner id="1" sx="-1" sy="1"  sz="1"  material="corner_purple"/>
  <xacro:corner id="2" sx="1"  sy="-1" sz="1"  material="corner_purple"/>
  <xacro:corner id="3" sx="-1" sy="-1" sz="1"  material="corner_purple"/>
  <xacro:corner id="4" sx="1"  sy="1"  sz="-1" material="corner_purple"/>
  <xacro:corner id="5" sx="-1" sy="1"  sz="-1" material="corner_purple"/>
  <xacro:corner id="6" sx="1"  sy="-1" sz="-1" material="corner_purple"/>
  <xacro:corner id="7" sx="-1" sy="-1" sz="-1" material="corner_purple"/>

</robot>
