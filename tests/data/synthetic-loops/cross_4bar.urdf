<?xml version="1.0"?>
<!-- a four-bar whose coupler hangs from the crank by a cross between a ball and a revolute through the ball's centre -->
<robot name="cross_4bar">
  <link name="base"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="crank"><inertial><origin xyz="0 0.05 0" rpy="0 0 0"/><mass value="0.2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="ball_1"/>
  <link name="ball_2"/>
  <link name="cross"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="coupler"><inertial><origin xyz="0.15 0.025 0" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="rocker"><inertial><origin xyz="0 0.075 0" rpy="0 0 0"/><mass value="0.2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="closing_a"/>
  <link name="closing_b"/>
  <joint name="mot" type="revolute"><parent link="base"/><child link="crank"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="ball_x" type="revolute"><parent link="crank"/><child link="ball_1"/><origin xyz="0 0.1 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="ball_y" type="revolute"><parent link="ball_1"/><child link="ball_2"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="ball_z" type="revolute"><parent link="ball_2"/><child link="cross"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="free_r" type="revolute"><parent link="cross"/><child link="coupler"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="free_o" type="revolute"><parent link="base"/><child link="rocker"/><origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="closing_a_frame" type="fixed"><parent link="rocker"/><child link="closing_a"/><origin xyz="0 0.15 0" rpy="0 0 0"/></joint>
  <joint name="closing_b_frame" type="fixed"><parent link="coupler"/><child link="closing_b"/><origin xyz="0.3 0.05 0" rpy="0 0 0"/></joint>
</robot>
