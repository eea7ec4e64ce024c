<?xml version="1.0"?>
<robot name="spherical_four_bar">
  <link name="base_link"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="crank"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="coupler"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="follower"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="cut_1"/>
  <link name="cut_1z"/>
  <link name="cut_2"/>
  <link name="cut_2z"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="crank"/>
    <origin xyz="0.0612887 0.00306702 0.156443" rpy="-0.0574303 0.341437 -1.15284"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="crank"/><child link="coupler"/>
    <origin xyz="0.0031592 0.045512 -0.0210298" rpy="-0.297398 -0.823956 -1.24447"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="base_link"/><child link="follower"/>
    <origin xyz="0.0213961 0.0543247 0.140045" rpy="-0.671363 -0.550199 0.112678"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_cut_1" type="fixed">
    <parent link="coupler"/><child link="cut_1"/>
    <origin xyz="-0.0205838 -0.0398148 -0.0201115" rpy="0.665976 -0.563346 0.119792"/>
  </joint>
  <joint name="j_cut_1z" type="fixed">
    <parent link="coupler"/><child link="cut_1z"/>
    <origin xyz="-0.0377369 -0.0729938 0.0131289" rpy="0.665976 -0.563346 0.119792"/>
  </joint>
  <joint name="j_cut_2" type="fixed">
    <parent link="follower"/><child link="cut_2"/>
    <origin xyz="0.0396359 0.0281408 -0.0248277" rpy="-0.191143 -0.930941 -2.2875"/>
  </joint>
  <joint name="j_cut_2z" type="fixed">
    <parent link="follower"/><child link="cut_2z"/>
    <origin xyz="0.0726658 0.0515915 0.00448256" rpy="-0.191143 -0.930941 -2.2875"/>
  </joint>
</robot>
