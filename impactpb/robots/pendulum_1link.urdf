<?xml version="1.0" encoding="utf-8"?>
<!--
  One-joint pendulum for analytic tests (event times, energy, small oscillations).

  A uniform slender rod of length l = 0.5 m and mass m = 1.0 kg hinged at the origin,
  rotating about z and lying along its local x axis:
    centre of mass at l/2 = 0.25 m,
    izz = iyy = m l^2 / 12 = 1/48 kg m^2 about the COM (slender rod),
    ixx = 1e-5 kg m^2 (rod axis; only there so the inertia is positive definite),
  so the inertia about the joint is J = m l^2 / 3 = 1/12 kg m^2 and the tip frame `tip`
  is at (0.5, 0, 0): x(q) = (0.5 cos q, 0.5 sin q, 0).
  With gravity (0, -g, 0): J q'' = -m g (l/2) cos q  (q = 0 horizontal),
  small oscillations about q = -pi/2 have omega^2 = 3 g / (2 l).
-->
<robot name="pendulum_1link">
  <material name="base_grey">
    <color rgba="0.35 0.35 0.38 1.0"/>
  </material>
  <material name="rod_green">
    <color rgba="0.20 0.70 0.35 1.0"/>
  </material>
  <material name="tip_red">
    <color rgba="0.85 0.10 0.10 1.0"/>
  </material>

  <link name="base">
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.06 0.03"/>
      </geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <link name="rod">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1.0e-5" ixy="0" ixz="0"
               iyy="0.020833333333333332" iyz="0" izz="0.020833333333333332"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.5"/>
      </geometry>
      <material name="rod_green"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="rod"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>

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
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <parent link="rod"/>
    <child link="tip"/>
  </joint>
</robot>
