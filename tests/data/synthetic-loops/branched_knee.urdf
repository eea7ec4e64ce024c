<?xml version="1.0"?>
<!-- a leg whose knee four-bar has its motor on the thigh (the TALOS-like leg of Gepetto's example-parallel-robots, simplified) -->
<robot name="branched_knee">
  <link name="base"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="thigh"><inertial><origin xyz="0 0 -0.15" rpy="0 0 0"/><mass value="2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="shank"><inertial><origin xyz="0 0 -0.15" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="foot"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="crank"><inertial><origin xyz="0.025 0 0" rpy="0 0 0"/><mass value="0.1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="ball_1"/>
  <link name="ball_2"/>
  <link name="rod"><inertial><origin xyz="0 0 -0.1" rpy="0 0 0"/><mass value="0.1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="closing_a"/>
  <link name="closing_b"/>
  <joint name="mot_hip" type="revolute"><parent link="base"/><child link="thigh"/><origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="free_knee" type="revolute"><parent link="thigh"/><child link="shank"/><origin xyz="0 0 -0.3" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="mot_ankle" type="revolute"><parent link="shank"/><child link="foot"/><origin xyz="0 0 -0.3" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="mot_knee" type="revolute"><parent link="thigh"/><child link="crank"/><origin xyz="0 0 -0.05" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="ball_x" type="revolute"><parent link="crank"/><child link="ball_1"/><origin xyz="0.05 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="ball_y" type="revolute"><parent link="ball_1"/><child link="ball_2"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="ball_z" type="revolute"><parent link="ball_2"/><child link="rod"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="closing_a_frame" type="fixed"><parent link="shank"/><child link="closing_a"/><origin xyz="0.05 0 -0.05" rpy="0 0 0"/></joint>
  <joint name="closing_b_frame" type="fixed"><parent link="rod"/><child link="closing_b"/><origin xyz="0 0 -0.3" rpy="0 0 0"/></joint>
</robot>
