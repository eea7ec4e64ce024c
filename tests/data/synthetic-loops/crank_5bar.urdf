<?xml version="1.0"?>
<!-- planar 5-bar (Gosselin and Angeles 1990) whose loop is listed from the crank: its sides are crank2 and distal2 -->
<robot name="crank_5bar">
  <link name="base"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="crank1"><inertial><origin xyz="0 0.05 0" rpy="0 0 0"/><mass value="0.2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="distal1"><inertial><origin xyz="0.05 0.05 0" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="distal2"><inertial><origin xyz="0.05 -0.05 0" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="tip"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1e-09"/><inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial></link>
  <link name="crank2"><inertial><origin xyz="0 0.05 0" rpy="0 0 0"/><mass value="0.2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="closing_a"/>
  <link name="closing_b"/>
  <joint name="mot1" type="revolute"><parent link="base"/><child link="crank1"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="free1" type="revolute"><parent link="crank1"/><child link="distal1"/><origin xyz="0 0.1 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="free_end" type="revolute"><parent link="distal1"/><child link="distal2"/><origin xyz="0.1 0.1 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="free_cut" type="revolute"><parent link="distal2"/><child link="tip"/><origin xyz="0.1 -0.1 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="mot2" type="revolute"><parent link="base"/><child link="crank2"/><origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="closing_a_frame" type="fixed"><parent link="crank2"/><child link="closing_a"/><origin xyz="0 0.1 0" rpy="0 0 0"/></joint>
  <joint name="closing_b_frame" type="fixed"><parent link="tip"/><child link="closing_b"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
</robot>
