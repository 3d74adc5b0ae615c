<?xml version="1.0" encoding="utf-8"?>
<!-- Bad-input fixture of tests/test_cli.py: robots/uemura_2link.urdf with link2's mass
     negated (-2.0 kg). impactpb must reject it with a one-line URDFError naming the link. -->
<robot name="uemura_2link_negative_mass">
  <material name="base_grey">
    <color rgba="0.35 0.35 0.38 1.0"/>
  </material>
  <material name="link1_blue">
    <color rgba="0.20 0.45 0.80 1.0"/>
  </material>
  <material name="link2_orange">
    <color rgba="0.95 0.55 0.15 1.0"/>
  </material>
  <material name="joint_black">
    <color rgba="0.10 0.10 0.10 1.0"/>
  </material>
  <material name="tip_red">
    <color rgba="0.85 0.10 0.10 1.0"/>
  </material>

  <!-- Fixed base: no inertial (it never moves). -->
  <link name="base">
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.08 0.04"/>
      </geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <link name="link1">
    <inertial>
      <origin xyz="0.13 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="1.0e-4" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <!-- cylinder along local x: URDF cylinders run along z, so pitch by +pi/2 -->
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.3"/>
      </geometry>
      <material name="link1_blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.025"/>
      </geometry>
      <material name="joint_black"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="-2.0"/>
      <inertia ixx="5.0e-5" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.25"/>
      </geometry>
      <material name="link2_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="joint_black"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <!-- Massless tip link: the point that strikes the surface. -->
  <link name="tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.015"/>
      </geometry>
      <material name="tip_red"/>
    </visual>
  </link>

  <joint name="tip_joint" type="fixed">
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="tip"/>
  </joint>
</robot>
