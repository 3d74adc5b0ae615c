<?xml version="1.0" encoding="utf-8"?>
<!--
  Two-joint planar arm of Uemura & Kawamura, Section V, Fig. 4
  ("Passivity-based Controllers for Periodic Motions of Multi-joint Robots with Impact Phenomena").

    m1 = 3.0 kg     m2 = 2.0 kg
    l1 = 0.3 m      l2 = 0.25 m
    lg1 = 0.13 m    lg2 = 0.1 m      (joint to centre of mass, along the link)
    I1 = 0.01 kg m^2, I2 = 0.005 kg m^2   (about the COM axis parallel to the joint axis z)

  Both joints rotate about z; the arm moves in the x-y plane and the tip frame `tip`
  sits at (l2, 0, 0) of link 2, so
    x(q) = (l1 cos q1 + l2 cos(q1+q2), l1 sin q1 + l2 sin(q1+q2), 0).
  The paper's gravity lies in the plane: load with gravity = (0, -9.81, 0).

  Inertia about the other principal axes: the links are modelled as slender rods along x,
  so ixx (about the rod axis) is small and iyy = izz. Only izz enters M(q) for planar motion
  about z; ixx and iyy are there so the rotational inertia is a physically valid rigid-body
  inertia (positive definite and satisfying the triangle inequality ixx + iyy >= izz, which
  impactpb checks on load).
-->
<robot name="uemura_2link">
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
      <mass value="2.0"/>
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
