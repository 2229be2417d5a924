<?xml version="1.0" ?>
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
<robot name="mobman">
  <material name="platform_blue">
    <color rgba="0.12 0.35 0.85 1"/>
  </material>
  <material name="tyre_black">
    <color rgba="0.08 0.08 0.08 1"/>
  </material>
  <material name="arm_orange">
    <color rgba="1.0 0.45 0.0 1"/>
  </material>
  <material name="arm_yellow">
    <color rgba="1.0 0.85 0.1 1"/>
  </material>
  <material name="tool_red">
    <color rgba="0.85 0.05 0.1 1"/>
  </material>
  <material name="caster_grey">
    <color rgba="0.5 0.5 0.5 1"/>
  </material>
  <!-- Platform: body frame at P; centre of mass at C = (d, 0). -->
  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0.2 0 0"/>
      <mass value="25.0"/>
      <inertia ixx="0.54" ixy="0" ixz="0" iyy="0.54" iyz="0" izz="0.9"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0.19 0 -0.03"/>
      <geometry>
        <box size="0.62 0.43999999999999995 0.06"/>
      </geometry>
      <material name="platform_blue"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0.19 0 -0.03"/>
      <geometry>
        <box size="0.62 0.54 0.06"/>
      </geometry>
    </collision>
  </link>
  <link name="right_wheel">
    <!-- massless wheel (PaperParams.m_w = 0, the paper's model) -->
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.04000000000000001" radius="0.1"/>
      </geometry>
      <material name="tyre_black"/>
    </visual>
    <visual>
      <!-- a hub marker so that the wheel's rotation is visible -->
      <origin rpy="1.5707963267948966 0 0" xyz="0.05500000000000001 0 0"/>
      <geometry>
        <box size="0.034999999999999996 0.020000000000000004 0.04200000000000001"/>
      </geometry>
      <material name="caster_grey"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.04000000000000001" radius="0.1"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin rpy="0 0 0" xyz="0 -0.25 0"/>
    <axis xyz="0 1 0"/>
    <!-- the paper prints no actuator limits: 60 N m (600 N at the rim) and 30 rad/s are chosen here -->
    <limit effort="60" velocity="30"/>
  </joint>
  <link name="left_wheel">
    <!-- massless wheel (PaperParams.m_w = 0, the paper's model) -->
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.04000000000000001" radius="0.1"/>
      </geometry>
      <material name="tyre_black"/>
    </visual>
    <visual>
      <!-- a hub marker so that the wheel's rotation is visible -->
      <origin rpy="1.5707963267948966 0 0" xyz="0.05500000000000001 0 0"/>
      <geometry>
        <box size="0.034999999999999996 0.020000000000000004 0.04200000000000001"/>
      </geometry>
      <material name="caster_grey"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.04000000000000001" radius="0.1"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin rpy="0 0 0" xyz="0 0.25 0"/>
    <axis xyz="0 1 0"/>
    <!-- the paper prints no actuator limits: 60 N m (600 N at the rim) and 30 rad/s are chosen here -->
    <limit effort="60" velocity="30"/>
  </joint>
  <!-- Passive caster, for looks only (massless, fixed). -->
  <link name="caster">
    <visual>
      <geometry>
        <sphere radius="0.05"/>
      </geometry>
      <material name="caster_grey"/>
    </visual>
  </link>
  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster"/>
    <origin rpy="0 0 0" xyz="0.4 0 -0.05"/>
  </joint>
  <!-- Link 1: yaws about z at C; centre of mass at height r1 (eq. 16, corrected). -->
  <link name="link1">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.2"/>
      <mass value="3.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.2"/>
      <geometry>
        <cylinder length="0.4" radius="0.078"/>
      </geometry>
      <material name="arm_orange"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.2"/>
      <geometry>
        <cylinder length="0.4" radius="0.078"/>
      </geometry>
    </collision>
  </link>
  <joint name="theta1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin rpy="0 0 0" xyz="0.2 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="200" lower="-6.283185307179586" upper="6.283185307179586" velocity="10"/>
  </joint>
  <!-- Link 2: pitches at the top of link 1; theta2 > 0 raises it. -->
  <link name="link2">
    <inertial>
      <origin rpy="0 0 0" xyz="0.25 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.25 0 0"/>
      <geometry>
        <cylinder length="0.5" radius="0.06"/>
      </geometry>
      <material name="arm_yellow"/>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0" xyz="0.25 0 0"/>
      <geometry>
        <cylinder length="0.5" radius="0.06"/>
      </geometry>
    </collision>
  </link>
  <joint name="theta2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin rpy="0 0 0" xyz="0 0 0.4"/>
    <axis xyz="0 -1 0"/>
    <limit effort="200" lower="-6.283185307179586" upper="6.283185307179586" velocity="10"/>
  </joint>
  <!-- Link 3: pitches at l2 along link 2. -->
  <link name="link3">
    <inertial>
      <origin rpy="0 0 0" xyz="0.2 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.2 0 0"/>
      <geometry>
        <cylinder length="0.4" radius="0.048"/>
      </geometry>
      <material name="arm_orange"/>
    </visual>
    <collision>
      <origin rpy="0 1.5707963267948966 0" xyz="0.2 0 0"/>
      <geometry>
        <cylinder length="0.4" radius="0.048"/>
      </geometry>
    </collision>
  </link>
  <joint name="theta3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin rpy="0 0 0" xyz="0.5 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="200" lower="-6.283185307179586" upper="6.283185307179586" velocity="10"/>
  </joint>
  <!-- End effector A, at l3 along link 3 (eq. 4). -->
  <link name="A">
    <visual>
      <geometry>
        <sphere radius="0.072"/>
      </geometry>
      <material name="tool_red"/>
    </visual>
  </link>
  <joint name="A_joint" type="fixed">
    <parent link="link3"/>
    <child link="A"/>
    <origin rpy="0 0 0" xyz="0.4 0 0"/>
  </joint>
</robot>
