# A planar 3-RPR parallel manipulator: three legs, each a revolute joint on the base, an
# actuated prismatic joint along the leg and a revolute joint on the platform, every R
# axis along the base z axis (Merlet, "Parallel Robots", 2nd ed., Springer 2006, §3.1 and
# Fig. 3.3; Gosselin, Sefrioui, Richard, Mech. Mach. Theory 27(2), 1992: its forward
# kinematics has up to six assembly modes, each leg two working modes, the sign of its
# length). Dimensions chosen, not symmetric (metres, radians):
#   base pivots A_i = (a_ix, a_iy, 0); platform pivots c_i = (b_ix, b_iy, 0) in the
#   platform frame, the platform plane at height hz; home p = (x0, y0, hz), rz = t0, so
#   C_i = p + Rz(t0) c_i; slider i along C_i - A_i in the xy plane, leg 3's turned by `skew` about z (its
#   line then passes beside the platform pivot: an offset slider).
# Declared motion planar: z, rx, ry stay at the reference's; task [x, y, rz].
gcasing: 1
name: planar 3-RPR (test)
source: "Merlet 2006, Sec. 3.1, Fig. 3.3; Gosselin, Sefrioui, Richard 1992; dimensions chosen"
units: m
task: [x, y, rz]
motion: planar
parameters:
  a1x: 0.0
  a1y: 0.0
  a2x: 0.62
  a2y: 0.05
  a3x: 0.27
  a3y: 0.55
  b1x: -0.11
  b1y: -0.06
  b2x: 0.13
  b2y: -0.04
  b3x: 0.01
  b3y: 0.12
  x0: 0.3
  y0: 0.22
  t0: {value: 0.2, unit: rad}
  hz: 0.05
  skew: {value: 0.15, unit: rad}
define:
  R0: rotz(t0)
  p0: [x0, y0, hz]
  A1: [a1x, a1y, 0]
  A2: [a2x, a2y, 0]
  A3: [a3x, a3y, 0]
  C1: p0 + R0 @ [b1x, b1y, 0]
  C2: p0 + R0 @ [b2x, b2y, 0]
  C3: p0 + R0 @ [b3x, b3y, 0]
  D1: C1 - A1
  D2: C2 - A2
  D3: C3 - A3
  s1: normalize([D1[0], D1[1], 0])    # in the plane (the pivots' heights differ)
  s2: normalize([D2[0], D2[1], 0])
  s3: rotz(skew) @ normalize([D3[0], D3[1], 0])
home: {x: x0, y: y0, z: hz, rz: t0}
legs:
  - name: leg1
    joints:
      - {name: R1b, type: R, point: A1, axis: [0, 0, 1]}
      - {name: P1, type: P, point: A1, axis: s1, actuated: true}
      - {name: R1p, type: R, point: C1, axis: [0, 0, 1]}
    attachment: [b1x, b1y, 0]
  - name: leg2
    joints:
      - {name: R2b, type: R, point: A2, axis: [0, 0, 1]}
      - {name: P2, type: P, point: A2, axis: s2, actuated: true}
      - {name: R2p, type: R, point: C2, axis: [0, 0, -1]}
    attachment: [b2x, b2y, 0]
  - name: leg3
    joints:
      - {name: R3b, type: R, point: A3, axis: [0, 0, 1]}
      - {name: P3, type: P, point: A3, axis: s3, actuated: true}
      - {name: R3p, type: R, point: C3, axis: [0, 0, 1]}
    attachment: [b3x, b3y, 0]
