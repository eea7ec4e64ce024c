<?xml version="1.0"?>
<robot name="spherical_parallel">
  <link name="base_link"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="prox1"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="dist1"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="prox2"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="dist2"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="prox3"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="dist3"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="platform"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="cut_2_1"/>
  <link name="cut_2_2"/>
  <link name="cut_3_1"/>
  <link name="cut_3_2"/>
  <joint name="m1" type="revolute">
    <parent link="base_link"/><child link="prox1"/>
    <origin xyz="0.0548795 0.029759 0.148795" rpy="-0.151887 -0.159756 -1.2683"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="d1" type="revolute">
    <parent link="prox1"/><child link="dist1"/>
    <origin xyz="-0.00628274 0.0360787 -0.015958" rpy="-0.522908 -0.666723 -0.648111"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="m2" type="revolute">
    <parent link="base_link"/><child link="prox2"/>
    <origin xyz="0.0937079 0.00543071 0.119426" rpy="-1.17029 -0.0837394 -1.92794"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="d2" type="revolute">
    <parent link="prox2"/><child link="dist2"/>
    <origin xyz="0.0362539 -0.00791205 -0.016488" rpy="0.762644 -0.384436 1.72995"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="m3" type="revolute">
    <parent link="base_link"/><child link="prox3"/>
    <origin xyz="0.0305743 0.0637079 0.114569" rpy="-1.27512 0.00039765 0.418345"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="d3" type="revolute">
    <parent link="prox3"/><child link="dist3"/>
    <origin xyz="-0.0336989 -0.0188133 -0.0182125" rpy="-0.874514 0.132465 2.18994"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="p1" type="revolute">
    <parent link="dist1"/><child link="platform"/>
    <origin xyz="-0.0340591 -0.00755619 -0.0141827" rpy="0.0798913 -0.768953 0.103691"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_cut_2_1" type="fixed">
    <parent link="platform"/><child link="cut_2_1"/>
    <origin xyz="-0.0209648 0.0537744 -0.010392" rpy="0.0490538 -0.968532 -1.25856"/>
  </joint>
  <joint name="j_cut_2_2" type="fixed">
    <parent link="dist2"/><child link="cut_2_2"/>
    <origin xyz="0.0671573 0.015145 -0.0626699" rpy="2.12545 1.21996 2.31952"/>
  </joint>
  <joint name="j_cut_3_1" type="fixed">
    <parent link="platform"/><child link="cut_3_1"/>
    <origin xyz="-0.0481399 0.0352046 -0.0866495" rpy="2.73427 -0.964027 2.99377"/>
  </joint>
  <joint name="j_cut_3_2" type="fixed">
    <parent link="dist3"/><child link="cut_3_2"/>
    <origin xyz="0.0578651 0.0294068 -0.0762082" rpy="-1.98435 -0.37186 -0.942483"/>
  </joint>
</robot>
