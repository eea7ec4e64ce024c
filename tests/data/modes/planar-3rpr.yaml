# Planar 3-RPR: base revolute joints at A_i, actuated prismatic legs, platform revolute
# joints at B_i, all revolute axes along z, a general (non-symmetric) geometry.
# Sources: J. Sefrioui, C. M. Gosselin, "On the quadratic nature of the singularity curves of
# planar three-degree-of-freedom parallel manipulators", Mech. Mach. Theory 30(4), 1995 (the
# 3-RPR model: for a fixed orientation the actuation singularities, the three leg lines
# concurrent or parallel, are a conic in x, y); J.-P. Merlet, "Parallel Robots", 2nd ed.,
# Springer 2006, ch. 6 (planar robots, the forward problem's assembly modes). Their numbers
# were not used: dimensions chosen (metres), no symmetry:
#   base pivots A1 = (0, 0), A2 = (0.50, 0.05), A3 = (0.15, 0.45);
#   platform pivots (platform frame) b1 = (-0.08, -0.05), b2 = (0.12, -0.03), b3 = (0.01, 0.10);
#   home (reference) x = 0.22, y = 0.17, rz = 0.3 rad.
# Leg i: R at A_i (axis z); P (actuated) along the leg, its axis the unit vector from A_i to
# B_i = p + Rz(rz) b_i at home (the slider turns with the first R); R at B_i (axis z), fixed
# to the platform (rigid end, attachment b_i). The leg's signed length s_i (B_i - A_i =
# s_i e_i, e_i the slider axis) is positive at home; its P value is s_i - |B_i - A_i|_home.
# Task [x, y, rz]; z, rx, ry are 0 (the platform moves in its plane).
gcasing: 1
name: planar 3-RPR (general geometry)
source: "Sefrioui and Gosselin, Mech. Mach. Theory 30(4) 1995; Merlet, Parallel Robots (2006), ch. 6; dimensions chosen"
units: m
task: [x, y, rz]
parameters:
  x0: {value: 0.22, unit: m, notes: home x}
  y0: {value: 0.17, unit: m, notes: home y}
  phi0: {value: 0.3, unit: rad, notes: home rz}
define:
  z: [0, 0, 1]
  p0: [x0, y0, 0]
  A1: [0, 0, 0]
  A2: [0.50, 0.05, 0]
  A3: [0.15, 0.45, 0]
  b1: [-0.08, -0.05, 0]
  b2: [0.12, -0.03, 0]
  b3: [0.01, 0.10, 0]
  B1: p0 + rotz(phi0) @ b1
  B2: p0 + rotz(phi0) @ b2
  B3: p0 + rotz(phi0) @ b3
home: {x: x0, y: y0, rz: phi0}
legs:
  - name: leg1
    joints:
      - {name: R1, type: R, point: A1, axis: z}
      - {name: P1, type: P, point: A1, axis: normalize(B1 - A1), actuated: true}
      - {name: S1, type: R, point: B1, axis: z}
    attachment: b1
  - name: leg2
    joints:
      - {name: R2, type: R, point: A2, axis: z}
      - {name: P2, type: P, point: A2, axis: normalize(B2 - A2), actuated: true}
      - {name: S2, type: R, point: B2, axis: z}
    attachment: b2
  - name: leg3
    joints:
      - {name: R3, type: R, point: A3, axis: z}
      - {name: P3, type: P, point: A3, axis: normalize(B3 - A3), actuated: true}
      - {name: S3, type: R, point: B3, axis: z}
    attachment: b3
motion: planar                 # z, rx, ry keep the reference's
