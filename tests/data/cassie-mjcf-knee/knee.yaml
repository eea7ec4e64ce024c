# Loop sidecar of knee.urdf (see its header: the knee loop of tests/data/pinocchio/closed_chain.xml,
# Pinocchio c51d9234f9e3, BSD-2-Clause): the MJCF connect left-achilles-rod ~ left-heel-spring,
# a 3d loop; the knee actuated (the MJCF declares no actuator).
closed_loop:
  - [achilles_end, heel_end]
type: [3d]
name_mot: [left-knee]
