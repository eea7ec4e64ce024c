# A planar five-bar linkage (2-RRR, e.g. Liu, Wang, Pritschow, "Kinematics, singularity
# and workspace of planar 5R symmetrical parallel mechanisms", Mech. Mach. Theory 41(2),
# 2006, Fig. 1; Bonev, Gosselin, "Singularity loci of planar parallel manipulators",
# Proc. 9th IFToMM World Congress 1995): two actuated base revolutes at A_1, A_2, elbows
# B_1, B_2, and the two distal links jointed at the end point P. The platform is leg 1's
# distal link (B_1 to P): leg 1 is R R ending on the platform frame; leg 2 is R R R, its
# last axis through P. Dimensions chosen, not symmetric (metres, radians): A_i =
# (a_ix, a_iy, 0), B_i = (e_ix, e_iy, 0), home P = (x0, y0, hz) with rz = t0 (the
# platform frame's turn at the reference is arbitrary: leg 1's distal link carries it).
# Declared motion planar (z, rx, ry at the reference's); task [x, y]: rz, the distal
# link's angle, is solved (its one condition).
gcasing: 1
name: planar five-bar (test)
source: "Liu, Wang, Pritschow 2006, Fig. 1; Bonev and Gosselin 1995; dimensions chosen"
units: m
task: [x, y]
motion: planar
parameters:
  a1x: 0.0
  a1y: 0.0
  a2x: 0.3
  a2y: 0.02
  e1x: -0.07
  e1y: 0.2
  e2x: 0.38
  e2y: 0.19
  x0: 0.12
  y0: 0.36
  t0: {value: 0.4, unit: rad}
  hz: 0.03
home: {x: x0, y: y0, z: hz, rz: t0}
legs:
  - name: leg1
    joints:
      - {name: R1b, type: R, point: [a1x, a1y, 0], axis: [0, 0, 1], actuated: true}
      - {name: R1e, type: R, point: [e1x, e1y, 0], axis: [0, 0, 1]}
    attachment: [0, 0, 0]
  - name: leg2
    joints:
      - {name: R2b, type: R, point: [a2x, a2y, 0], axis: [0, 0, 1], actuated: true}
      - {name: R2e, type: R, point: [e2x, e2y, 0], axis: [0, 0, 1]}
      - {name: R2p, type: R, point: [x0, y0, hz], axis: [0, 0, 1]}
    attachment: [0, 0, 0]
