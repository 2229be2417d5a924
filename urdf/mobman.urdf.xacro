<?xml version="1.0"?>
<!--
  Three-link mobile manipulator of Guo & Hu (2005), parametric in the paper's symbols.

  Frames (all lengths in metres, masses in kg, inertias in kg m^2):
    base_link  P, the midpoint of the rear axle (the URDF root). x forward, z up.
               z = 0 is the axle plane, which is also the arm's mount plane
               (eq. 4: z_A = l1 + l2 sin th2 + l3 sin(th2+th3)); the floor is at z = -R.
    link1      yaws about z at C, a distance d ahead of P.
    link2      pitches about -y at height l1 (theta2 > 0 raises the link).
    link3      pitches about -y at l2 along link 2.
    A          the end effector, at l3 along link 3.
  The wheels are massless by default (m_w = 0, as in the paper): each wheel link then
  carries an explicit zero <inertial>, so that no tool infers a mass from its cylinder.
  With m_w > 0 each wheel is a uniform solid cylinder of radius R and width 0.4 R.
  Only the yaw inertias of the platform (J0) and of link 1 (J1) enter the planar
  dynamics; their other moments are chosen to satisfy the triangle inequality.
  Links 2 and 3 have isotropic inertia J2*I and J3*I about their centres of mass.

  Render with the defaults:  python -m mobman_pin.description render
-->
<robot name="mobman" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!-- The paper's symbols (defaults must equal mobman_pin.PaperParams()). -->
  <xacro:arg name="R" default="0.1"/>
  <xacro:arg name="D" default="0.25"/>
  <xacro:arg name="d" default="0.2"/>
  <xacro:arg name="l1" default="0.4"/>
  <xacro:arg name="l2" default="0.5"/>
  <xacro:arg name="l3" default="0.4"/>
  <xacro:arg name="r1" default="0.2"/>
  <xacro:arg name="r2" default="0.25"/>
  <xacro:arg name="r3" default="0.2"/>
  <xacro:arg name="m0" default="25.0"/>
  <xacro:arg name="m1" default="3.0"/>
  <xacro:arg name="m2" default="2.0"/>
  <xacro:arg name="m3" default="1.0"/>
  <xacro:arg name="J0" default="0.9"/>
  <xacro:arg name="J1" default="0.02"/>
  <xacro:arg name="J2" default="0.05"/>
  <xacro:arg name="J3" default="0.02"/>
  <xacro:arg name="m_w" default="0.0"/>

  <xacro:property name="R" value="$(arg R)"/>
  <xacro:property name="D" value="$(arg D)"/>
  <xacro:property name="d" value="$(arg d)"/>
  <xacro:property name="l1" value="$(arg l1)"/>
  <xacro:property name="l2" value="$(arg l2)"/>
  <xacro:property name="l3" value="$(arg l3)"/>
  <xacro:property name="J0" value="$(arg J0)"/>
  <xacro:property name="m_w" value="$(arg m_w)"/>

  <!-- Visual-only dimensions, derived from the symbols. -->
  <xacro:property name="wheel_width" value="${0.4 * R}"/>
  <xacro:property name="deck_h" value="${0.6 * R}"/>
  <xacro:property name="deck_rear" value="${-1.2 * R}"/>
  <xacro:property name="deck_front" value="${d + 2.0 * R + 0.1}"/>
  <xacro:property name="deck_w" value="${2.0 * D - wheel_width - 0.02}"/>
  <xacro:property name="arm_radius" value="${0.06 * (l1 + l2 + l3) / 1.3}"/>

  <material name="platform_blue"><color rgba="0.12 0.35 0.85 1"/></material>
  <material name="tyre_black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="arm_orange"><color rgba="1.0 0.45 0.0 1"/></material>
  <material name="arm_yellow"><color rgba="1.0 0.85 0.1 1"/></material>
  <material name="tool_red"><color rgba="0.85 0.05 0.1 1"/></material>
  <material name="caster_grey"><color rgba="0.5 0.5 0.5 1"/></material>

  <xacro:macro name="isotropic_inertial" params="mass inertia x y z">
    <inertial>
      <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${inertia}" ixy="0" ixz="0" iyy="${inertia}" iyz="0" izz="${inertia}"/>
    </inertial>
  </xacro:macro>

  <!-- Platform: body frame at P; centre of mass at C = (d, 0). -->
  <link name="base_link">
    <inertial>
      <origin xyz="${d} 0 0" rpy="0 0 0"/>
      <mass value="$(arg m0)"/>
      <inertia ixx="${0.6 * J0}" ixy="0" ixz="0" iyy="${0.6 * J0}" iyz="0" izz="${J0}"/>
    </inertial>
    <visual>
      <origin xyz="${(deck_front + deck_rear) / 2} 0 ${-deck_h / 2}" rpy="0 0 0"/>
      <geometry><box size="${deck_front - deck_rear} ${deck_w} ${deck_h}"/></geometry>
      <material name="platform_blue"/>
    </visual>
    <collision>
      <origin xyz="${(deck_front + deck_rear) / 2} 0 ${-deck_h / 2}" rpy="0 0 0"/>
      <geometry><box size="${deck_front - deck_rear} ${2.0 * D + wheel_width} ${deck_h}"/></geometry>
    </collision>
  </link>

  <xacro:macro name="wheel" params="side y">
    <link name="${side}_wheel">
      <xacro:if value="${m_w > 0}">
        <!-- uniform solid cylinder about its axle (link y): spin m_w R^2 / 2, diametral m_w (3 R^2 + w^2) / 12 -->
        <inertial>
          <origin xyz="0 0 0" rpy="0 0 0"/>
          <mass value="${m_w}"/>
          <inertia ixx="${m_w * (3 * R * R + wheel_width * wheel_width) / 12}" ixy="0" ixz="0"
                   iyy="${m_w * R * R / 2}" iyz="0" izz="${m_w * (3 * R * R + wheel_width * wheel_width) / 12}"/>
        </inertial>
      </xacro:if>
      <xacro:unless value="${m_w > 0}">
        <!-- massless wheel (PaperParams.m_w = 0, the paper's model) -->
        <inertial>
          <origin xyz="0 0 0" rpy="0 0 0"/>
          <mass value="0"/>
          <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
        </inertial>
      </xacro:unless>
      <visual>
        <origin xyz="0 0 0" rpy="${pi / 2} 0 0"/>
        <geometry><cylinder radius="${R}" length="${wheel_width}"/></geometry>
        <material name="tyre_black"/>
      </visual>
      <visual>
        <!-- a hub marker so that the wheel's rotation is visible -->
        <origin xyz="${0.55 * R} 0 0" rpy="${pi / 2} 0 0"/>
        <geometry><box size="${0.35 * R} ${0.2 * R} ${1.05 * wheel_width}"/></geometry>
        <material name="caster_grey"/>
      </visual>
      <collision>
        <origin xyz="0 0 0" rpy="${pi / 2} 0 0"/>
        <geometry><cylinder radius="${R}" length="${wheel_width}"/></geometry>
      </collision>
    </link>
    <joint name="${side}_wheel_joint" type="continuous">
      <parent link="base_link"/>
      <child link="${side}_wheel"/>
      <origin xyz="0 ${y} 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <!-- the paper prints no actuator limits: 60 N m (600 N at the rim) and 30 rad/s are chosen here -->
      <limit effort="60" velocity="30"/>
    </joint>
  </xacro:macro>
  <xacro:wheel side="right" y="${-D}"/>
  <xacro:wheel side="left" y="${D}"/>

  <!-- Passive caster, for looks only (massless, fixed). -->
  <link name="caster">
    <visual>
      <geometry><sphere radius="${R / 2}"/></geometry>
      <material name="caster_grey"/>
    </visual>
  </link>
  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster"/>
    <origin xyz="${deck_front - R} 0 ${-R / 2}" rpy="0 0 0"/>
  </joint>

  <!-- Link 1: yaws about z at C; centre of mass at height r1 (eq. 16, corrected). -->
  <link name="link1">
    <xacro:isotropic_inertial mass="$(arg m1)" inertia="$(arg J1)" x="0" y="0" z="$(arg r1)"/>
    <visual>
      <origin xyz="0 0 ${l1 / 2}" rpy="0 0 0"/>
      <geometry><cylinder radius="${1.3 * arm_radius}" length="${l1}"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 ${l1 / 2}" rpy="0 0 0"/>
      <geometry><cylinder radius="${1.3 * arm_radius}" length="${l1}"/></geometry>
    </collision>
  </link>
  <joint name="theta1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="${d} 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="${-2 * pi}" upper="${2 * pi}" effort="200" velocity="10"/>
  </joint>

  <!-- Link 2: pitches at the top of link 1; theta2 > 0 raises it. -->
  <link name="link2">
    <xacro:isotropic_inertial mass="$(arg m2)" inertia="$(arg J2)" x="$(arg r2)" y="0" z="0"/>
    <visual>
      <origin xyz="${l2 / 2} 0 0" rpy="0 ${pi / 2} 0"/>
      <geometry><cylinder radius="${arm_radius}" length="${l2}"/></geometry>
      <material name="arm_yellow"/>
    </visual>
    <collision>
      <origin xyz="${l2 / 2} 0 0" rpy="0 ${pi / 2} 0"/>
      <geometry><cylinder radius="${arm_radius}" length="${l2}"/></geometry>
    </collision>
  </link>
  <joint name="theta2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 ${l1}" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="${-2 * pi}" upper="${2 * pi}" effort="200" velocity="10"/>
  </joint>

  <!-- Link 3: pitches at l2 along link 2. -->
  <link name="link3">
    <xacro:isotropic_inertial mass="$(arg m3)" inertia="$(arg J3)" x="$(arg r3)" y="0" z="0"/>
    <visual>
      <origin xyz="${l3 / 2} 0 0" rpy="0 ${pi / 2} 0"/>
      <geometry><cylinder radius="${0.8 * arm_radius}" length="${l3}"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <collision>
      <origin xyz="${l3 / 2} 0 0" rpy="0 ${pi / 2} 0"/>
      <geometry><cylinder radius="${0.8 * arm_radius}" length="${l3}"/></geometry>
    </collision>
  </link>
  <joint name="theta3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="${l2} 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="${-2 * pi}" upper="${2 * pi}" effort="200" velocity="10"/>
  </joint>

  <!-- End effector A, at l3 along link 3 (eq. 4). -->
  <link name="A">
    <visual>
      <geometry><sphere radius="${1.2 * arm_radius}"/></geometry>
      <material name="tool_red"/>
    </visual>
  </link>
  <joint name="A_joint" type="fixed">
    <parent link="link3"/>
    <child link="A"/>
    <origin xyz="${l3} 0 0" rpy="0 0 0"/>
  </joint>
</robot>
