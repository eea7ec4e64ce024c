# Spherical 3-RRR with coaxial motor axes: the three actuated first axes are all the base
# z axis, and every axis passes through the centre O, the platform reference point.
# Sources: C. M. Gosselin, J. Angeles, "The optimum kinematic design of a spherical
# three-degree-of-freedom parallel manipulator", ASME J. Mech. Transm. Autom. Des. 111(2),
# 1989 (the spherical 3-RRR and its Jacobians); I. A. Bonev, C. M. Gosselin, "Analytical
# determination of the workspace of symmetrical spherical parallel mechanisms", IEEE T-RO
# 22(5), 2006 (the symmetrical architecture: base axes at angle beta1 from the base axis of
# symmetry, here beta1 = 0, i.e. coaxial motors; platform axes at angle beta2 from the
# platform's). Dimensions chosen (the coaxial case of Bonev and Gosselin's family):
#   link angles alpha1 = 60 deg (motor axis u = z to the intermediate axis v_i) and
#   alpha2 = 85 deg (v_i to the platform axis w_i);
#   platform axes w_i at beta2 = 100 deg from the platform z axis, azimuths 0, 120, 240 deg.
# Leg i: R (actuated) about u = z; R about v_i; R about w_i, fixed to the platform (rigid
# end). At the reference (platform frame world-aligned) v_i has azimuth psi_i + delta with
#   cos(delta) = (cos alpha2 - cos alpha1 cos beta2) / (sin alpha1 sin beta2),
# delta > 0: the solution of the leg's inverse kinematics with det[u, v_i, w_i] < 0
# (tests/mode_oracles.py). Joint points are on the axes at r = 0.1 m from O (any point of
# an axis serves; r sets the length scale).
# Task [rx, ry, rz]; x, y, z are 0 (the platform only turns about O).
gcasing: 1
name: spherical 3-RRR, coaxial motors
source: "Gosselin and Angeles, ASME JMTAD 111(2) 1989; Bonev and Gosselin, IEEE T-RO 22(5) 2006 (beta1 = 0); dimensions chosen"
units: m
task: [rx, ry, rz]
parameters:
  alpha1: {value: 60, unit: deg, notes: angle from the motor axis u to the intermediate axis v}
  alpha2: {value: 85, unit: deg, notes: angle from v to the platform axis w}
  beta2: {value: 100, unit: deg, notes: angle of the platform axes w from the platform z axis}
  r: {value: 0.1, unit: m, notes: distance from O of the joint points written}
define:
  delta: acos((cos(alpha2) - cos(alpha1) * cos(beta2)) / (sin(alpha1) * sin(beta2)))
  u: [0, 0, 1]
  v: "rotz(delta) @ [sin(alpha1), 0, cos(alpha1)]"
  w: [sin(beta2), 0, cos(beta2)]
home: {rx: 0, ry: 0, rz: 0}
legs:
  - repeat: {count: 3}          # psi_i = 0, 120, 240 degrees about the base z axis
    legs:
      - name: "leg{i}"
        joints:
          - {name: "M{i}", type: R, point: r * u, axis: u, actuated: true}
          - {name: "V{i}", type: R, point: r * v, axis: v}
          - {name: "W{i}", type: R, point: r * w, axis: w}
        attachment: r * w
motion: spherical              # the platform only turns about O (x, y, z stay 0)
