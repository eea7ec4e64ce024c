# A planar 3-RRR parallel manipulator: three legs, each an actuated revolute joint on the
# base, an elbow revolute and a revolute joint on the platform, every axis along the base
# z axis (Gosselin and Angeles, "Singularity analysis of closed-loop kinematic chains",
# IEEE Trans. Robot. Autom. 6(3), 1990, Fig. 2; Merlet, "Parallel Robots", 2006, §3.1).
# Dimensions chosen, not symmetric (metres, radians): base pivots A_i = (a_ix, a_iy, 0),
# elbows B_i = (e_ix, e_iy, he), platform pivots c_i = (b_ix, b_iy, 0) in the platform
# frame, the platform plane at height hz; home p = (x0, y0, hz), rz = t0, so
# C_i = p + Rz(t0) c_i. Leg 2's elbow axis is written as -z (the same line).
# Declared motion planar: z, rx, ry stay at the reference's; task [x, y, rz].
gcasing: 1
name: planar 3-RRR (test)
source: "Gosselin and Angeles 1990, Fig. 2; Merlet 2006, Sec. 3.1; dimensions chosen"
units: m
task: [x, y, rz]
motion: planar
parameters:
  a1x: 0.0
  a1y: 0.0
  a2x: 0.6
  a2y: -0.03
  a3x: 0.31
  a3y: 0.52
  e1x: 0.08
  e1y: 0.21
  e2x: 0.55
  e2y: 0.24
  e3x: 0.08
  e3y: 0.41
  b1x: -0.09
  b1y: -0.05
  b2x: 0.11
  b2y: -0.06
  b3x: 0.0
  b3y: 0.1
  x0: 0.3
  y0: 0.2
  t0: {value: -0.1, unit: rad}
  he: 0.02
  hz: 0.04
define:
  R0: rotz(t0)
  p0: [x0, y0, hz]
home: {x: x0, y: y0, z: hz, rz: t0}
legs:
  - name: leg1
    joints:
      - {name: R1b, type: R, point: [a1x, a1y, 0], axis: [0, 0, 1], actuated: true}
      - {name: R1e, type: R, point: [e1x, e1y, he], axis: [0, 0, 1]}
      - {name: R1p, type: R, point: "p0 + R0 @ [b1x, b1y, 0]", axis: [0, 0, 1]}
    attachment: [b1x, b1y, 0]
  - name: leg2
    joints:
      - {name: R2b, type: R, point: [a2x, a2y, 0], axis: [0, 0, 1], actuated: true}
      - {name: R2e, type: R, point: [e2x, e2y, he], axis: [0, 0, -1]}
      - {name: R2p, type: R, point: "p0 + R0 @ [b2x, b2y, 0]", axis: [0, 0, 1]}
    attachment: [b2x, b2y, 0]
  - name: leg3
    joints:
      - {name: R3b, type: R, point: [a3x, a3y, 0], axis: [0, 0, 1], actuated: true}
      - {name: R3e, type: R, point: [e3x, e3y, he], axis: [0, 0, 1]}
      - {name: R3p, type: R, point: "p0 + R0 @ [b3x, b3y, 0]", axis: [0, 0, 1]}
    attachment: [b3x, b3y, 0]
