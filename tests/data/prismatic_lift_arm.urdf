<?xml version="1.0"?>
<!-- A mixed arm: a prismatic lift (m, m/s, N) carrying a revolute swing (rad, rad/s, N·m). -->
<robot name="tapper">
  <link name="base"/>
  <link name="slider">
    <inertial><origin xyz="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="arm">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0001" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="lift" type="prismatic">
    <parent link="base"/><child link="slider"/><axis xyz="0 0 1"/>
    <limit lower="-0.5" upper="0.5" effort="100" velocity="2"/>
    <dynamics damping="1.0" friction="3.0"/>
  </joint>
  <joint name="swing" type="revolute">
    <parent link="slider"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="10"/>
  </joint>
  <joint name="jt" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.2 0 0"/></joint>
</robot>
