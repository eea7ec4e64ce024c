<?xml version="1.0"?>
<robot name="double_parallelogram">
  <link name="base_link"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="crank_a"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="crank_b"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="crank_c"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="coupler"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="cut_b_1"/>
  <link name="cut_b_1z"/>
  <link name="cut_b_2"/>
  <link name="cut_b_2z"/>
  <link name="cut_c_1"/>
  <link name="cut_c_1z"/>
  <link name="cut_c_2"/>
  <link name="cut_c_2z"/>
  <joint name="j_a" type="revolute">
    <parent link="base_link"/><child link="crank_a"/>
    <origin xyz="0.01 -0.02 0.03" rpy="0.0814349 -0.571345 1.12321"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_b" type="revolute">
    <parent link="base_link"/><child link="crank_b"/>
    <origin xyz="0.0771212 0.0365354 0.0779426" rpy="0.572306 0.0734654 -0.411232"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_c" type="revolute">
    <parent link="base_link"/><child link="crank_c"/>
    <origin xyz="0.144242 0.0930708 0.125885" rpy="-0.576173 -0.0199803 2.81306"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_coupler" type="revolute">
    <parent link="crank_a"/><child link="coupler"/>
    <origin xyz="0.059614 0.0533496 3.46945e-18" rpy="6.82272e-17 7.01317e-18 0.44"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_cut_b_1" type="fixed">
    <parent link="coupler"/><child link="cut_b_1"/>
    <origin xyz="0.0689498 -0.0724287 -1.38778e-17" rpy="2.45957e-17 -3.07702e-17 -1.23"/>
  </joint>
  <joint name="j_cut_b_1z" type="fixed">
    <parent link="coupler"/><child link="cut_b_1z"/>
    <origin xyz="0.0689498 -0.0724287 0.050001" rpy="2.45957e-17 -3.07702e-17 -1.23"/>
  </joint>
  <joint name="j_cut_b_2" type="fixed">
    <parent link="crank_b"/><child link="cut_b_2"/>
    <origin xyz="-0.053896 0.0591204 -6.93889e-18" rpy="1.37449e-17 -6.30557e-17 2.14"/>
  </joint>
  <joint name="j_cut_b_2z" type="fixed">
    <parent link="crank_b"/><child link="cut_b_2z"/>
    <origin xyz="-0.053896 0.0591204 0.05" rpy="1.37449e-17 -6.30557e-17 2.14"/>
  </joint>
  <joint name="j_cut_c_1" type="fixed">
    <parent link="coupler"/><child link="cut_c_1"/>
    <origin xyz="0.1379 -0.144857 -2.77556e-17" rpy="4.80479e-17 3.35628e-17 -1.65"/>
  </joint>
  <joint name="j_cut_c_1z" type="fixed">
    <parent link="coupler"/><child link="cut_c_1z"/>
    <origin xyz="0.1379 -0.144857 0.05" rpy="4.80479e-17 3.35628e-17 -1.65"/>
  </joint>
  <joint name="j_cut_c_2" type="fixed">
    <parent link="crank_c"/><child link="cut_c_2"/>
    <origin xyz="0.0478267 -0.0641296 -3.46945e-18" rpy="-2.42667e-17 -5.33739e-17 -0.17"/>
  </joint>
  <joint name="j_cut_c_2z" type="fixed">
    <parent link="crank_c"/><child link="cut_c_2z"/>
    <origin xyz="0.0478267 -0.0641296 0.05" rpy="-2.42667e-17 -5.33739e-17 -0.17"/>
  </joint>
</robot>
