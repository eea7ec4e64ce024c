# Delta-linear robot: three vertical linear actuators, each driving a spatial
# parallelogram of two SS rods to a translating platform.
# Source: Kanaan, Wenger, Caro, Chablat, "Singularity analysis of lower-mobility
# parallel manipulators using Grassmann-Cayley algebra", Sec. V.B, Fig. 5, Eqs. (29)-(31).
# No dimensions are given there; these are chosen (metres):
#   rail radius R = 0.25, platform attachment radius r = 0.05, rod length L = 0.30,
#   distance between the two rods of a parallelogram d = 0.06.
# Rail i (i = 1, 2, 3) stands at angle t_i = 0, 120, 240 degrees; e_i = (cos t_i, sin t_i, 0),
# tangent w_i = (-sin t_i, cos t_i, 0), vertical rail axis z.
# World origin: the platform centre at home (platform level, at z = 0).
# Home: p = (0, 0, 0); carriage i at C_i = R e_i + h z with h = sqrt(L^2 - (R - r)^2)
#   = sqrt(0.05) = 0.22360679775 (the rods go down and inwards at atan(h / (R - r))
#   = 48.1896851042 degrees to the horizontal).
# Rod ij (j = 1, 2): first sphere A_ij = C_i -/+ (d/2) w_i, platform sphere
#   B_ij = p + r e_i -/+ (d/2) w_i, so A_i1A_i2 = B_i1B_i2 = d w_i (a parallelogram);
#   |A_ij - B_ij| = L exactly.
# Each leg: the actuated carriage P_i is the leg's shared joint; each branch is one
# rod (SS joint, far sphere at its attachment).
# Expected behaviour: pure translation (platform orientation stays 0). Each leg applies two
# parallel actuation forces along its rods, equivalently one force and a constraint moment
# normal to the parallelogram plane, n_i = w_i x s_i1. Parallel singularity when
# [s11 . (s21 x s31)] [(n2 x n3) . n1] = 0 (Eq. (31)), e.g. rods of the three legs parallel
# to one plane; serial singularity of leg i when its rods are horizontal (normal to the rail).
# At home neither factor vanishes.
# Written parametrically (docs/parameters.md): only the source's parameters are numbers;
# the explicit form, to 12 significant digits, is tests/data/explicit/delta-linear.yaml.
gcasing: 1
name: Delta-linear
source: "Kanaan et al., Sec. V.B, Fig. 5; dimensions chosen"
units: m
task: [x, y, z]
parameters:
  R: {value: 0.25, unit: m, notes: rail radius}
  r: {value: 0.05, unit: m, notes: platform attachment radius}
  L: {value: 0.30, unit: m, notes: rod length}
  d: {value: 0.06, unit: m, notes: distance between the two rods of a parallelogram}
define:
  h: sqrt(L**2 - (R - r)**2)    # carriage height at home
home: {x: 0, y: 0, z: 0}
legs:
  - repeat: {count: 3}          # rails at t_i = 0, 120, 240 degrees about the z axis
    legs:
      - name: "leg{i}"
        joints:
          - {name: "P{i}", type: P, point: [R, 0, h], axis: [0, 0, 1], actuated: true}
        branches:
          - name: "rod{i}1"
            joints:
              - {name: "SS{i}1", type: SS, point: [R, -d/2, h], length: L}
            attachment: [r, -d/2, 0]
          - name: "rod{i}2"
            joints:
              - {name: "SS{i}2", type: SS, point: [R, d/2, h], length: L}
            attachment: [r, d/2, 0]
motion: translational           # the platform keeps its orientation (checked at load)
