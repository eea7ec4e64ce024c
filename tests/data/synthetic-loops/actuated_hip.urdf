<?xml version="1.0"?>
<!-- an actuated concurrent-revolute hip (two motors and a passive revolute meeting at O = (0, 0, 0.3)) and a rod from a ball at T = (0.15, 0.1, 0.3) on the platform to a 3d cut at B = (0.2, 0, 0) on the base -->
<robot name="actuated_hip">
  <link name="base"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="hip_z"/>
  <link name="hip_x"/>
  <link name="platform"><inertial><origin xyz="0.05 0.05 0" rpy="0 0 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="top_1"/>
  <link name="top_2"/>
  <link name="rod"><inertial><origin xyz="0.025 -0.05 -0.15" rpy="0 0 0"/><mass value="0.1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="closing_a"/>
  <link name="closing_b"/>
  <joint name="mot_z" type="revolute"><parent link="base"/><child link="hip_z"/><origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="mot_x" type="revolute"><parent link="hip_z"/><child link="hip_x"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="free_y" type="revolute"><parent link="hip_x"/><child link="platform"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="top_x" type="revolute"><parent link="platform"/><child link="top_1"/><origin xyz="0.15 0.1 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="top_y" type="revolute"><parent link="top_1"/><child link="top_2"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="top_z" type="revolute"><parent link="top_2"/><child link="rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="closing_a_frame" type="fixed"><parent link="base"/><child link="closing_a"/><origin xyz="0.2 0 0" rpy="0 0 0"/></joint>
  <joint name="closing_b_frame" type="fixed"><parent link="rod"/><child link="closing_b"/><origin xyz="0.05 -0.1 -0.3" rpy="0 0 0"/></joint>
</robot>
