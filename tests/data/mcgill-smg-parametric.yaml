# The McGill SMG of robots/mcgill-smg.yaml written by its dimensions, so that tests can
# draw random generic ones with load(..., overrides=...) (tests/test_smg.py). At the
# default values it is robots/mcgill-smg.yaml (tests/test_smg.py checks this).
# Source: J. Angeles, S. Caro, W. Khan, A. Morozov, "The design and prototyping of an
# innovative Schoenflies motion generator", Proc. IMechE C 220 (2006); analysed in
# Kanaan, Wenger, Caro, Chablat, Sec. V.C, Fig. 6, Eq. (32). Two R-Pa-Pa-R legs, all R
# axes vertical; in each leg the base R and the first parallelogram are actuated.
#   base R axes (vertical) through B_1 = (-b, 0, 0), B_2 = (b, 0, 0); the first Pa's lower
#   pivot P_i = B_i + h0 z; arm and forearm lengths L1, L2; platform R axes through the
#   platform points (-c, 0, 0), (c, 0, 0); the elbow E_i "up" in the leg's vertical plane,
#   as in robots/mcgill-smg.yaml.
gcasing: 1
name: McGill SMG (parametric)
source: "Angeles et al. 2006; Kanaan et al., Sec. V.C, Fig. 6; dimensions chosen"
units: m
task: [x, y, z, rz]
parameters:
  b: {value: 0.20, unit: m, notes: half the distance between the base R axes}
  h0: {value: 0.15, unit: m, notes: height of the first Pa's lower pivot}
  L1: {value: 0.30, unit: m, notes: arm (first Pa) link length}
  L2: {value: 0.30, unit: m, notes: forearm (second Pa) link length}
  c: {value: 0.05, unit: m, notes: half the distance between the platform R axes}
  hx: {value: 0.0, unit: m, notes: home x}
  hy: {value: 0.30, unit: m, notes: home y}
  hz: {value: 0.10, unit: m, notes: home z}
define:
  ez: [0, 0, 1]
  B1: [-b, 0, 0]
  B2: [b, 0, 0]
  P1: B1 + h0 * ez
  P2: B2 + h0 * ez
  C1: [hx - c, hy, hz]
  C2: [hx + c, hy, hz]
  v1: normalize([C1[0] - B1[0], C1[1] - B1[1], 0])
  v2: normalize([C2[0] - B2[0], C2[1] - B2[1], 0])
  u1: cross(ez, v1)
  u2: cross(ez, v2)
  d1: C1 - P1
  d2: C2 - P2
  a1: (L1**2 - L2**2 + dot(d1, d1)) / (2 * norm(d1))
  a2: (L1**2 - L2**2 + dot(d2, d2)) / (2 * norm(d2))
  n1: normalize(cross(d1, u1))
  n2: normalize(cross(d2, u2))
  E1: P1 + a1 * normalize(d1) + sqrt(L1**2 - a1**2) * n1
  E2: P2 + a2 * normalize(d2) + sqrt(L1**2 - a2**2) * n2
  t11: E1 - P1
  t12: C1 - E1
  t21: E2 - P2
  t22: C2 - E2
home: {x: hx, y: hy, z: hz, rz: 0}
motion: schoenflies
legs:
  - name: leg1
    joints:
      - {name: R1b, type: R, point: B1, axis: ez, actuated: true}
      - {name: Pa11, type: Pa, point: P1, axis: u1, link: t11, actuated: true}
      - {name: Pa12, type: Pa, point: E1, axis: u1, link: t12}
      - {name: R1p, type: R, point: C1, axis: ez}
    attachment: [-c, 0, 0]
  - name: leg2
    joints:
      - {name: R2b, type: R, point: B2, axis: ez, actuated: true}
      - {name: Pa21, type: Pa, point: P2, axis: u2, link: t21, actuated: true}
      - {name: Pa22, type: Pa, point: E2, axis: u2, link: t22}
      - {name: R2p, type: R, point: C2, axis: ez}
    attachment: [c, 0, 0]
