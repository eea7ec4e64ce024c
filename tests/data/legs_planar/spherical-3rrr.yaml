# A spherical 3-RRR parallel manipulator: three legs of three revolute joints, all nine
# axes through one point O, the base joints actuated (Gosselin and Angeles, "The optimum
# kinematic design of a spherical three-degree-of-freedom parallel manipulator",
# J. Mech. Transm. Autom. Des. 111(2), 1989, Fig. 1; the Agile Eye, Gosselin, St-Pierre,
# Gagné, IEEE Robot. Autom. Mag. 3(4), 1996, has its axes mutually orthogonal).
# Dimensions chosen, not symmetric (radians): the platform's reference point at O =
# (ox, oy, oz); leg i's base axis u_i = Rz(pu_i) Ry(tu_i) e_z, elbow axis v_i = Rz(pv_i)
# Ry(tv_i) e_z, platform axis w_i = Rz(pw_i) Ry(tw_i) e_z, at the reference pose
# (rx0, ry0, rz0); the angles between each leg's axes are 55-100 degrees (away from the
# legs' stretched and folded singularities). Declared motion spherical: x, y, z stay at O; task [rx, ry, rz].
gcasing: 1
name: spherical 3-RRR (test)
source: "Gosselin and Angeles 1989, Fig. 1; axis directions chosen"
units: m
task: [rx, ry, rz]
motion: spherical
length_scale: 0.2
parameters:
  ox: 0.05
  oy: -0.02
  oz: 0.3
  pu1: -0.13
  tu1: 2.01
  pv1: -1.04
  tv1: 1.12
  pw1: 0.74
  tw1: 0.45
  pu2: 2.22
  tu2: 2.34
  pv2: 2.78
  tv2: 1.01
  pw2: 1.21
  tw2: 1.23
  pu3: 4.01
  tu3: 2.3
  pv3: 2.61
  tv3: 1.95
  pw3: 3.06
  tw3: 0.92
  rx0: 0.05
  ry0: -0.08
  rz0: 0.3
define:
  O: [ox, oy, oz]
home: {x: ox, y: oy, z: oz, rx: rx0, ry: ry0, rz: rz0}
legs:
  - name: leg1
    joints:
      - {name: R1b, type: R, point: O, axis: "rotz(pu1) @ roty(tu1) @ [0, 0, 1]", actuated: true}
      - {name: R1e, type: R, point: O, axis: "rotz(pv1) @ roty(tv1) @ [0, 0, 1]"}
      - {name: R1p, type: R, point: O, axis: "rotz(pw1) @ roty(tw1) @ [0, 0, 1]"}
    attachment: [0, 0, 0]
  - name: leg2
    joints:
      - {name: R2b, type: R, point: O, axis: "rotz(pu2) @ roty(tu2) @ [0, 0, 1]", actuated: true}
      - {name: R2e, type: R, point: O, axis: "rotz(pv2) @ roty(tv2) @ [0, 0, 1]"}
      - {name: R2p, type: R, point: O, axis: "rotz(pw2) @ roty(tw2) @ [0, 0, 1]"}
    attachment: [0, 0, 0]
  - name: leg3
    joints:
      - {name: R3b, type: R, point: O, axis: "rotz(pu3) @ roty(tu3) @ [0, 0, 1]", actuated: true}
      - {name: R3e, type: R, point: O, axis: "rotz(pv3) @ roty(tv3) @ [0, 0, 1]"}
      - {name: R3p, type: R, point: O, axis: "rotz(pw3) @ roty(tw3) @ [0, 0, 1]"}
    attachment: [0, 0, 0]
