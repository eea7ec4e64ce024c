<?xml version="1.0"?>
<!-- The knee (Achilles) loop of the MJCF Cassie's left leg, written by hand from
     tests/data/pinocchio/closed_chain.xml (Pinocchio unittest/models/closed_chain.xml at
     commit c51d9234f9e3, BSD-2-Clause: see tests/data/pinocchio/LICENSE and README.md).
     Root link = body left-hip-pitch (the base). Each joint origin is its MJCF body's pos and
     xyaxes (x, y normalised, z = x × y) turned by Rz(-ref), so that a URDF joint value is
     the MJCF one (left-knee ref -45°, left-tarsus ref 58°: origins without rotation, up to
     the MJCF's 5-digit xyaxes, 3.8e-7 rad about z for the tarsus); hinge axes z (MJCF's
     default). The ball joint left-achilles-rod is three revolutes about its body's x, y, z
     (x along the rod). The springs left-shin and left-heel-spring are fixed joints at 0
     (held: the real robot's stiff springs). Loop frames: achilles_end at the connect anchor
     (0.5012 0 0) of left-achilles-rod; heel_end on left-heel-spring where that anchor lies
     at the MJCF qpos0 (MuJoCo's connect: body2's point taken at qpos0). Sidecar: knee.yaml. -->
<robot name="cassie-mjcf-knee">
  <link name="left-hip-pitch"/>
  <link name="rod_x"/>
  <link name="rod_y"/>
  <link name="left-achilles-rod"/>
  <link name="achilles_end"/>
  <link name="left-knee"/>
  <link name="left-shin"/>
  <link name="left-tarsus"/>
  <link name="left-heel-spring"/>
  <link name="heel_end"/>
  <joint name="left-achilles-rod_x" type="revolute">
    <parent link="left-hip-pitch"/><child link="rod_x"/>
    <origin xyz="0 0 0.045" rpy="-0.055093638073534734 0.07215851142448004 -0.6529979526804661"/>
    <axis xyz="1 0 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="left-achilles-rod_y" type="revolute">
    <parent link="rod_x"/><child link="rod_y"/>
    <axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="left-achilles-rod_z" type="revolute">
    <parent link="rod_y"/><child link="left-achilles-rod"/>
    <axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="achilles_end_joint" type="fixed">
    <parent link="left-achilles-rod"/><child link="achilles_end"/>
    <origin xyz="0.5012 0 0"/>
  </joint>
  <joint name="left-knee" type="revolute">
    <parent link="left-hip-pitch"/><child link="left-knee"/>
    <origin xyz="0.12 0 0.0045"/>
    <axis xyz="0 0 1"/><limit lower="-2.862" upper="-0.646" effort="1" velocity="1"/>
  </joint>
  <joint name="left-shin_fixed" type="fixed">
    <parent link="left-knee"/><child link="left-shin"/>
    <origin xyz="0.06068 0.04741 0"/>
  </joint>
  <joint name="left-tarsus" type="revolute">
    <parent link="left-shin"/><child link="left-tarsus"/>
    <origin xyz="0.43476 0.02 0" rpy="0 0 3.8491698461929745e-07"/>
    <axis xyz="0 0 1"/><limit lower="0.873" upper="2.967" effort="1" velocity="1"/>
  </joint>
  <joint name="left-heel-spring_fixed" type="fixed">
    <parent link="left-tarsus"/><child link="left-heel-spring"/>
    <origin xyz="-0.01269 -0.03059 0.00092" rpy="-0.06894265986589901 -0.03695621711190856 2.7207093584059807"/>
  </joint>
  <joint name="heel_end_joint" type="fixed">
    <parent link="left-heel-spring"/><child link="heel_end"/>
    <origin xyz="0.11943353177609833 -0.00866334487595602 -0.0015684639269512675"/>
  </joint>
</robot>
