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
    <origin xyz="0.01 -0.02 0.03" rpy="0.081434894312745 -0.571345227214666 1.1232140233747094"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_b" type="revolute">
    <parent link="base_link"/><child link="crank_b"/>
    <origin xyz="0.07712121661589577 0.03653542083811438 0.0779425538604203" rpy="0.572306277426634 0.07346536593110405 -0.4112315044480434"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_c" type="revolute">
    <parent link="base_link"/><child link="crank_c"/>
    <origin xyz="0.14424243323179156 0.09307084167622877 0.1258851077208406" rpy="-0.5761726108610942 -0.01998032572583145 2.813064979682938"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_coupler" type="revolute">
    <parent link="crank_a"/><child link="coupler"/>
    <origin xyz="0.059613952187589636 0.053349570800295835 3.469446951953614e-18" rpy="6.822723748846126e-17 7.013171900004929e-18 0.43999999999999995"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_cut_b_1" type="fixed">
    <parent link="coupler"/><child link="cut_b_1"/>
    <origin xyz="0.06894984329517473 -0.0724287174370143 -1.3877787807814457e-17" rpy="2.459574307503584e-17 -3.0770187197168004e-17 -1.23"/>
  </joint>
  <joint name="j_cut_b_1z" type="fixed">
    <parent link="coupler"/><child link="cut_b_1z"/>
    <origin xyz="0.06894984329517473 -0.07242871743701428 0.04999999999999999" rpy="2.459574307503584e-17 -3.0770187197168004e-17 -1.23"/>
  </joint>
  <joint name="j_cut_b_2" type="fixed">
    <parent link="crank_b"/><child link="cut_b_2"/>
    <origin xyz="-0.05389597084756486 0.059120422244757685 -6.938893903907228e-18" rpy="1.3744936223433631e-17 -6.305566055644185e-17 2.14"/>
  </joint>
  <joint name="j_cut_b_2z" type="fixed">
    <parent link="crank_b"/><child link="cut_b_2z"/>
    <origin xyz="-0.05389597084756487 0.05912042224475769 0.05" rpy="1.3744936223433631e-17 -6.305566055644185e-17 2.14"/>
  </joint>
  <joint name="j_cut_c_1" type="fixed">
    <parent link="coupler"/><child link="cut_c_1"/>
    <origin xyz="0.13789968659034943 -0.14485743487402858 -2.7755575615628914e-17" rpy="4.804794113574596e-17 3.3562798882666225e-17 -1.65"/>
  </joint>
  <joint name="j_cut_c_1z" type="fixed">
    <parent link="coupler"/><child link="cut_c_1z"/>
    <origin xyz="0.13789968659034946 -0.14485743487402855 0.049999999999999975" rpy="4.804794113574596e-17 3.3562798882666225e-17 -1.65"/>
  </joint>
  <joint name="j_cut_c_2" type="fixed">
    <parent link="crank_c"/><child link="cut_c_2"/>
    <origin xyz="0.04782671858298389 -0.06412959527070218 -3.469446951953614e-18" rpy="-2.4266697942227634e-17 -5.3373886269479104e-17 -0.16999999999999962"/>
  </joint>
  <joint name="j_cut_c_2z" type="fixed">
    <parent link="crank_c"/><child link="cut_c_2z"/>
    <origin xyz="0.04782671858298389 -0.06412959527070217 0.04999999999999999" rpy="-2.4266697942227634e-17 -5.3373886269479104e-17 -0.16999999999999962"/>
  </joint>
</robot>
