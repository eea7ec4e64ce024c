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
    <origin xyz="0.06128865042060317 0.003067024369095249 0.15644325210301585" rpy="-0.057430286344361495 0.34143732127122317 -1.152839071346868"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="crank"/><child link="coupler"/>
    <origin xyz="0.003159195852926456 0.045512035938487384 -0.02102983107174561" rpy="-0.2973980513499664 -0.8239557589471649 -1.244471170590657"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="base_link"/><child link="follower"/>
    <origin xyz="0.02139612232263223 0.05432465321284133 0.14004542874831488" rpy="-0.6713625585953935 -0.5501988973625305 0.11267831644955369"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_cut_1" type="fixed">
    <parent link="coupler"/><child link="cut_1"/>
    <origin xyz="-0.02058377811441103 -0.039814802400099505 -0.020111535647787535" rpy="0.665975554947369 -0.563345769866063 0.11979200800622115"/>
  </joint>
  <joint name="j_cut_1z" type="fixed">
    <parent link="coupler"/><child link="cut_1z"/>
    <origin xyz="-0.03773692654308691 -0.07299380440018242 0.013128851312389491" rpy="0.665975554947369 -0.563345769866063 0.11979200800622115"/>
  </joint>
  <joint name="j_cut_2" type="fixed">
    <parent link="follower"/><child link="cut_2"/>
    <origin xyz="0.0396358683240982 0.028140842793062185 -0.024827696846937808" rpy="-0.19114290022011188 -0.9309412282786488 -2.287495637933595"/>
  </joint>
  <joint name="j_cut_2z" type="fixed">
    <parent link="follower"/><child link="cut_2z"/>
    <origin xyz="0.07266575859418001 0.05159154512061403 0.004482555780614017" rpy="-0.19114290022011188 -0.9309412282786488 -2.287495637933595"/>
  </joint>
</robot>
