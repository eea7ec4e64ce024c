# Orthoglide: three-axis translational PKM with three orthogonal actuated linear joints
# (along x, y, z) and three identical P-R-Pa-R legs.
# Source: D. Chablat, P. Wenger, "Architecture optimization of a 3-DOF translational parallel
# mechanism for machining applications, the Orthoglide", IEEE Trans. Robotics and
# Automation 19(3), 2003. (Kanaan et al. do not treat the Orthoglide; their Sec. V.B treats
# the two-rod version of such a parallelogram leg on the Delta-linear.)
# Leg model: P-R-Pa-R, as in the Orthoglide paper: the actuated slider P_i, a revolute R_ia on
# the carriage, the parallelogram Pa_i (one Pa joint), and a revolute R_ib on the platform. The
# R axes run along the parallelogram's short sides (direction w_i), the Pa's four pivots are
# normal to its plane (axis v_i = w_i x a_i). This is chosen over two SS rods because it is
# the paper's own joint sequence (a parallelogram with revolute pivots, as on the
# prototype) and it carries no idle rod spins. It is not the same constraint as two SS rods:
# an SS-rod parallelogram leg applies one constraint moment (normal to its plane, Sec. V.B),
# this P-R-Pa-R leg two (normal to w_i), so the robot is overconstrained (six constraint
# moments on three rotations); both give a translating platform.
# Dimensions (metres): parallelogram link length L = 0.31 (the value usually quoted for the
# IRCCyN prototype; not re-checked against the paper, which was not at hand), platform
# offset e = 0.05 from the tool centre point to each platform R axis (chosen).
# Leg i (i = x, y, z): actuation direction a_i = e_x, e_y, e_z; w_i = a_(i+1) cyclically
# (w_x = e_y, w_y = e_z, w_z = e_x; chosen); v_i = w_i x a_i.
# Home (reference): the isotropic configuration, tool centre point p = 0, each parallelogram
# link parallel to its actuator: B_i = p - e a_i (platform R axis), A_i = B_i - L a_i (carriage
# R axis and Pa parent pivot), Pa link t_i = L a_i.
#   leg x: a = (1, 0, 0), w = (0, 1, 0), Pa axis v = (0, 0, -1), A = (-0.36, 0, 0), B = (-0.05, 0, 0)
#   leg y: a = (0, 1, 0), w = (0, 0, 1), Pa axis v = (-1, 0, 0), A = (0, -0.36, 0), B = (0, -0.05, 0)
#   leg z: a = (0, 0, 1), w = (1, 0, 0), Pa axis v = (0, -1, 0), A = (0, 0, -0.36), B = (0, 0, -0.05)
# Expected behaviour: pure translation (orientation stays 0); each leg (rank-4 chain: three
# translations and the rotation about w_i) applies one actuation force along its links and two
# constraint moments normal to w_i, so no constraint singularity occurs (the w_i are fixed and
# independent). Leg (serial) singularity when the links of leg i are normal to its actuator
# (t_i . a_i = 0); parallel singularity when the three link directions are coplanar. At the
# isotropic home the links are mutually orthogonal and parallel to the actuators.
gcasing: 1
name: Orthoglide
source: "Chablat and Wenger, IEEE Trans. Robot. Autom. 19(3) 2003; platform offset chosen"
units: m
task: [x, y, z]
home: {x: 0, y: 0, z: 0}
legs:
  - name: legx
    joints:
      - {name: P1, type: P, point: [-0.36, 0, 0], axis: [1, 0, 0], actuated: true}
      - {name: R1a, type: R, point: [-0.36, 0, 0], axis: [0, 1, 0]}
      - {name: Pa1, type: Pa, point: [-0.36, 0, 0], axis: [0, 0, -1], link: [0.31, 0, 0]}
      - {name: R1b, type: R, point: [-0.05, 0, 0], axis: [0, 1, 0]}
    attachment: [-0.05, 0, 0]
  - name: legy
    joints:
      - {name: P2, type: P, point: [0, -0.36, 0], axis: [0, 1, 0], actuated: true}
      - {name: R2a, type: R, point: [0, -0.36, 0], axis: [0, 0, 1]}
      - {name: Pa2, type: Pa, point: [0, -0.36, 0], axis: [-1, 0, 0], link: [0, 0.31, 0]}
      - {name: R2b, type: R, point: [0, -0.05, 0], axis: [0, 0, 1]}
    attachment: [0, -0.05, 0]
  - name: legz
    joints:
      - {name: P3, type: P, point: [0, 0, -0.36], axis: [0, 0, 1], actuated: true}
      - {name: R3a, type: R, point: [0, 0, -0.36], axis: [1, 0, 0]}
      - {name: Pa3, type: Pa, point: [0, 0, -0.36], axis: [0, -1, 0], link: [0, 0, 0.31]}
      - {name: R3b, type: R, point: [0, 0, -0.05], axis: [1, 0, 0]}
    attachment: [0, 0, -0.05]
motion: translational
