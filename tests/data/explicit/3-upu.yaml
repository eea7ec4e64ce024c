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
# The geometry below is the home assembly p = (0, 0, 0.35); its values are those
# formulas to 12 significant digits. Each leg applies one actuation force along the leg
# and one constraint moment about n_i = (first axis) x (second axis) (Sec. V.A).
gcasing: 1
name: 3-UPU (Tsai)
source: "Tsai 1996; Kanaan et al., Sec. V.A, Fig. 4"
units: m
task: [x, y, z]
home: {x: 0, y: 0, z: 0.35}
length_scale: 0.3
legs:
  - name: leg1
    joints:
      - {name: U1b, type: U, point: [0.3, 0, 0], axes: [[0, 1, 0], [0.919145030018, 0, 0.393919298579]]}
      - {name: P1, type: P, point: [0.3, 0, 0], axis: [-0.393919298579, 0, 0.919145030018], actuated: true}
      - {name: U1p, type: U, point: [0.15, 0, 0.35], axes: [[0.919145030018, 0, 0.393919298579], [0, 1, 0]]}
    attachment: [0.15, 0, 0]
  - name: leg2
    joints:
      - {name: U2b, type: U, point: [-0.15, 0.259807621135, 0], axes: [[-0.866025403784, -0.5, 0], [-0.459572515009, 0.796002945758, 0.393919298579]]}
      - {name: P2, type: P, point: [-0.15, 0.259807621135, 0], axis: [0.19695964929, -0.341144119611, 0.919145030018], actuated: true}
      - {name: U2p, type: U, point: [-0.075, 0.129903810568, 0.35], axes: [[-0.459572515009, 0.796002945758, 0.393919298579], [-0.866025403784, -0.5, 0]]}
    attachment: [-0.075, 0.129903810568, 0]
  - name: leg3
    joints:
      - {name: U3b, type: U, point: [-0.15, -0.259807621135, 0], axes: [[0.866025403784, -0.5, 0], [-0.459572515009, -0.796002945758, 0.393919298579]]}
      - {name: P3, type: P, point: [-0.15, -0.259807621135, 0], axis: [0.19695964929, 0.341144119611, 0.919145030018], actuated: true}
      - {name: U3p, type: U, point: [-0.075, -0.129903810568, 0.35], axes: [[-0.459572515009, -0.796002945758, 0.393919298579], [0.866025403784, -0.5, 0]]}
    attachment: [-0.075, -0.129903810568, 0]
motion: translational
