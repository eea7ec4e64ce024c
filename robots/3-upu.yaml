# Tsai's translational 3-UPU parallel manipulator.
# Source: L.-W. Tsai, "Kinematics of a three-dof platform with three extensible limbs",
# Recent Advances in Robot Kinematics, 1996; analysed in Kanaan, Wenger, Caro, Chablat,
# "Singularity analysis of lower-mobility parallel manipulators using Grassmann-Cayley
# algebra", Sec. V.A, Fig. 4.
# Parameters (metres): base joint centres A_i = 0.30 e_i, platform joint centres
# B_i = p + 0.15 e_i, e_i = (cos t_i, sin t_i, 0) with t_i = 0, 120, 240 degrees.
# In leg i the first U axis is tangent to the base circle, (-sin t_i, cos t_i, 0); the
# second axis of the base U and the first axis of the platform U are parallel, both
# normal to the first axis and to the leg; the last axis is parallel to the first.
# The geometry below is the home assembly p = (0, 0, 0.35), computed from those parameters
# (docs/parameters.md): leg 1 is written once at t_1 = 0 and the pattern copies it rotated
# by 120 and 240 degrees about the base z axis (the explicit form, to 12 significant
# digits, is tests/data/explicit/3-upu.yaml). Each leg applies one actuation force along
# the leg and one constraint moment about n_i = (first axis) x (second axis) (Sec. V.A).
gcasing: 1
name: 3-UPU (Tsai)
source: "Tsai 1996; Kanaan et al., Sec. V.A, Fig. 4"
units: m
task: [x, y, z]
parameters:
  a: {value: 0.30, unit: m, notes: base joint circle radius}
  b: {value: 0.15, unit: m, notes: platform joint circle radius}
  h: {value: 0.35, unit: m, notes: home height of the platform}
define:
  A: [a, 0, 0]                  # base joint centre of leg 1
  B: [b, 0, h]                  # platform joint centre of leg 1 at home (world)
  u1: [0, 1, 0]                 # first U axis, tangent to the base circle
  s: normalize(B - A)           # leg direction
  u2: cross(u1, s)              # normal to the first axis and to the leg
home: {x: 0, y: 0, z: h}
length_scale: a
legs:
  - repeat: {count: 3}          # t_i = 0, 120, 240 degrees about the base z axis
    legs:
      - name: "leg{i}"
        joints:
          - {name: "U{i}b", type: U, point: A, axes: [u1, u2]}
          - {name: "P{i}", type: P, point: A, axis: s, actuated: true}
          - {name: "U{i}p", type: U, point: B, axes: [u2, u1]}
        attachment: [b, 0, 0]
motion: translational           # the platform keeps its orientation (checked at load)
