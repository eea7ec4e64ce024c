# Planar five-bar (2-RRRRR... a closed chain A1 B1 P B2 A2 of five revolute joints, the two
# base joints actuated), as the DexTAR: L.-T. Bourbonnais, P. Bigras, I. A. Bonev,
# "Minimum-time trajectory planning and control of a pick-and-place five-bar parallel
# robot", IEEE/ASME Trans. Mechatronics 20(2), 2015. Its dimensions were not used:
# dimensions chosen (metres), not symmetric:
#   base pivots A1 = (0, 0), A2 = (0.25, 0); proximal links |A1 B1| = 0.20, |A2 B2| = 0.18;
#   distal links |B1 P| = 0.28, |B2 P| = 0.26; home (reference) end point P = (0.10, 0.30).
# At home B1 is on the left of the ray A1 -> P and B2 on the right of A2 -> P
# ("elbows out").
# The platform frame is at the end point P: leg 1 is R (actuated) at A1, R at B1, and its
# distal link B1 P is the platform (rigid end, attachment [0, 0, 0]: the platform's rz is
# the angle that link turns); leg 2 is R (actuated) at A2, R at B2, R at P (rigid end).
# Every axis is z. Working modes: each leg's elbow (the sign of z . ((B - A) x (P - B))),
# 2 x 2 = 4; assembly modes: the two intersections P of the circles about B1 and B2, 2
# (tests/mode_oracles.py).
# Task [x, y]; z, rx, ry are 0; rz is solved.
gcasing: 1
name: planar five-bar (DexTAR architecture)
source: "Bourbonnais, Bigras and Bonev, IEEE/ASME T-Mech 20(2) 2015 (architecture); dimensions chosen"
units: m
task: [x, y]
parameters:
  a2: {value: 0.25, unit: m, notes: x of the second base pivot}
  l1: {value: 0.20, unit: m, notes: proximal link of leg 1}
  l2: {value: 0.28, unit: m, notes: distal link of leg 1}
  l3: {value: 0.18, unit: m, notes: proximal link of leg 2}
  l4: {value: 0.26, unit: m, notes: distal link of leg 2}
  x0: {value: 0.10, unit: m, notes: home x of P}
  y0: {value: 0.30, unit: m, notes: home y of P}
define:
  z: [0, 0, 1]
  A1: [0, 0, 0]
  A2: [a2, 0, 0]
  P: [x0, y0, 0]
  d1: norm(P - A1)
  e1: normalize(P - A1)
  c1: (l1**2 - l2**2 + d1**2) / (2 * d1)
  B1: A1 + c1 * e1 + sqrt(l1**2 - c1**2) * cross(z, e1)
  d2: norm(P - A2)
  e2: normalize(P - A2)
  c2: (l3**2 - l4**2 + d2**2) / (2 * d2)
  B2: A2 + c2 * e2 - sqrt(l3**2 - c2**2) * cross(z, e2)
home: {x: x0, y: y0}
legs:
  - name: leg1
    joints:
      - {name: M1, type: R, point: A1, axis: z, actuated: true}
      - {name: E1, type: R, point: B1, axis: z}
    attachment: [0, 0, 0]
  - name: leg2
    joints:
      - {name: M2, type: R, point: A2, axis: z, actuated: true}
      - {name: E2, type: R, point: B2, axis: z}
      - {name: T2, type: R, point: P, axis: z}
    attachment: [0, 0, 0]
motion: planar                 # z, rx, ry keep the reference's
