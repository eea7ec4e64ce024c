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
    <origin xyz="0.05487950036474267 0.029759000729485334 0.14879500364742665" rpy="-0.1518870899372291 -0.15975580984216947 -1.2683011146982066"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="d1" type="revolute">
    <parent link="prox1"/><child link="dist1"/>
    <origin xyz="-0.006282736892504285 0.03607866508454023 -0.01595800912318516" rpy="-0.5229076005636293 -0.6667225596718549 -0.6481108896860434"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="m2" type="revolute">
    <parent link="base_link"/><child link="prox2"/>
    <origin xyz="0.0937078638060769 0.005430712064641036 0.11942571724714529" rpy="-1.1702944798704473 -0.08373944483731609 -1.9279446844487886"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="d2" type="revolute">
    <parent link="prox2"/><child link="dist2"/>
    <origin xyz="0.036253934391396875 -0.007912051531554548 -0.016488036737512448" rpy="0.7626443638619017 -0.38443563748888643 1.7299527790352793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="m3" type="revolute">
    <parent link="base_link"/><child link="prox3"/>
    <origin xyz="0.030574282752854717 0.06370786380607689 0.11456928793535898" rpy="-1.2751211632390893 0.0003976496750052067 0.41834545520768457"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="d3" type="revolute">
    <parent link="prox3"/><child link="dist3"/>
    <origin xyz="-0.03369885521427808 -0.018813283306996213 -0.01821246268648954" rpy="-0.8745143226174796 0.13246488085169428 2.1899371240230066"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="p1" type="revolute">
    <parent link="dist1"/><child link="platform"/>
    <origin xyz="-0.03405910407652787 -0.007556194384214886 -0.014182666822721101" rpy="0.07989127195234269 -0.7689534140957445 0.10369089252835724"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="j_cut_2_1" type="fixed">
    <parent link="platform"/><child link="cut_2_1"/>
    <origin xyz="-0.020964844801115386 0.053774374959563345 -0.010392022518519933" rpy="0.04905378769911786 -0.9685321843995863 -1.2585606301977306"/>
  </joint>
  <joint name="j_cut_2_2" type="fixed">
    <parent link="dist2"/><child link="cut_2_2"/>
    <origin xyz="0.06715730621060867 0.015144980650853415 -0.06266987701675979" rpy="2.1254459567360042 1.2199620654339942 2.319518348141804"/>
  </joint>
  <joint name="j_cut_3_1" type="fixed">
    <parent link="platform"/><child link="cut_3_1"/>
    <origin xyz="-0.04813991271981777 0.035204560199914414 -0.08664952584221154" rpy="2.7342725808117345 -0.9640269813676247 2.993773105098168"/>
  </joint>
  <joint name="j_cut_3_2" type="fixed">
    <parent link="dist3"/><child link="cut_3_2"/>
    <origin xyz="0.05786508969433708 0.02940678792346968 -0.0762082471502846" rpy="-1.9843545401460696 -0.37186009497195 -0.9424827471904164"/>
  </joint>
</robot>
