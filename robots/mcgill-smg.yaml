# McGill Schoenflies Motion Generator (SMG): two R-Pa-Pa-R legs, all R axes vertical;
# in each leg the base R and the first parallelogram (Pa) are actuated.
# Source: J. Angeles, S. Caro, W. Khan, A. Morozov, "The design and prototyping of an
# innovative Schoenflies motion generator", Proc. IMechE C 220 (2006); analysed in
# Kanaan, Wenger, Caro, Chablat, Sec. V.C, Fig. 6, Eq. (32). Task [x, y, z, rz]: three
# translations and the rotation phi = rz about the vertical; rx = ry = 0 by the legs' constraints.
# No published dimensions were at hand: the numbers below are chosen (metres, radians).
#   base R axes (vertical) through B_1 = (-b, 0, 0), B_2 = (b, 0, 0), b = 0.20;
#   lower pivot of the first Pa on the rotating column at P_i = B_i + h0 z, h0 = 0.15;
#   parallelogram link lengths |t_i1| = L1 = 0.30 (arm), |t_i2| = L2 = 0.30 (forearm);
#   platform R axes (vertical) through the platform points c_1 = (-c, 0, 0), c_2 = (c, 0, 0),
#   c = 0.05 (platform frame); home p = (0, 0.30, 0.10), rz = 0, so C_i = p + c_i.
# Geometry at home (computed):
#   v_i = horizontal unit vector from B_i towards C_i (the leg's vertical plane is span(v_i, z));
#   u_i = z x v_i (parallelogram revolute axes, horizontal, normal to the leg plane);
#   elbow E_i in the leg plane with |E_i - P_i| = L1, |C_i - E_i| = L2 ("elbow up"):
#   E_i = P_i + a d_i/|d_i| + sqrt(L1^2 - a^2) n_i, d_i = C_i - P_i,
#   a = (L1^2 - L2^2 + |d_i|^2) / (2 |d_i|), n_i = unit(u_i x d_i) with n_i . z > 0;
#   t_i1 = E_i - P_i, t_i2 = C_i - E_i (the two Pa of a leg share the axis u_i, coplanar).
#   leg 1: B_1 = (-0.2, 0, 0), P_1 = (-0.2, 0, 0.15), elbow E_1 = (-0.108681165856, 0.182637668288, 0.369782512163), C_1 = (-0.05, 0.3, 0.1)
#     leg plane direction v_1 = (0.4472135955, 0.894427191, 0), u_1 = (-0.894427191, 0.4472135955, 0)
#     t_11 = (0.0913188341442, 0.182637668288, 0.219782512163), t_12 = (0.0586811658558, 0.117362331712, -0.269782512163) (angle between them 111.168448846 deg)
#   leg 2: B_2 = (0.2, 0, 0), P_2 = (0.2, 0, 0.15), elbow E_2 = (0.108681165856, 0.182637668288, 0.369782512163), C_2 = (0.05, 0.3, 0.1)
#     leg plane direction v_2 = (-0.4472135955, 0.894427191, 0), u_2 = (-0.894427191, -0.4472135955, 0)
#     t_21 = (-0.0913188341442, 0.182637668288, 0.219782512163), t_22 = (-0.0586811658558, 0.117362331712, -0.269782512163) (angle between them 111.168448846 deg)
#   angle between the two leg planes: 53.1301023542 deg (not parallel).
# Each Pa's child pivot is the next joint's point: the second Pa hangs from the elbow E_i
# and the platform R sits at the forearm's end C_i; the branch meets the platform rigidly at C_i.
# Expected behaviour: Schoenflies motion, rx = ry = 0 everywhere. Each leg (rank 4 chain)
# applies two actuation forces (along u_i and along t_i2, both through C_i) and two
# constraint moments normal to z. Parallel singularity when (m1 x m2) . m3 = 0 (Sec. IV.C,
# Eq. (18)), m_i = u_i x t_i2 normal to the plane of leg i's two forces, m3 = (C_1 - C_2) x z;
# in particular when m1 || m2 (Fig. 7). With these dimensions, moving from home along x
# (y = 0.3, z = 0.1, rz = 0) meets it at x = 0.238774 (both the condition and the smallest
# singular value of the actuators-locked velocity equations vanish there); parallel leg
# planes alone (e.g. y = 0) are not singular here. Leg (serial) singularities: arm and
# forearm parallel (t_i1 || t_i2), or the platform pivot C_i on its leg's base axis.
gcasing: 1
name: McGill SMG
source: "Angeles et al. 2006; Kanaan et al., Sec. V.C, Fig. 6; dimensions chosen"
units: m
task: [x, y, z, rz]
home: {x: 0, y: 0.3, z: 0.1, rz: 0}
motion: schoenflies             # the platform turns about z only, rx = ry = 0 (checked at load)
legs:
  - name: leg1
    joints:
      - {name: R1b, type: R, point: [-0.2, 0, 0], axis: [0, 0, 1], actuated: true}
      - {name: Pa11, type: Pa, point: [-0.2, 0, 0.15], axis: [-0.894427191, 0.4472135955, 0], link: [0.0913188341442, 0.182637668288, 0.219782512163], actuated: true}
      - {name: Pa12, type: Pa, point: [-0.108681165856, 0.182637668288, 0.369782512163], axis: [-0.894427191, 0.4472135955, 0], link: [0.0586811658558, 0.117362331712, -0.269782512163]}
      - {name: R1p, type: R, point: [-0.05, 0.3, 0.1], axis: [0, 0, 1]}
    attachment: [-0.05, 0, 0]
  - name: leg2
    joints:
      - {name: R2b, type: R, point: [0.2, 0, 0], axis: [0, 0, 1], actuated: true}
      - {name: Pa21, type: Pa, point: [0.2, 0, 0.15], axis: [-0.894427191, -0.4472135955, 0], link: [-0.0913188341442, 0.182637668288, 0.219782512163], actuated: true}
      - {name: Pa22, type: Pa, point: [0.108681165856, 0.182637668288, 0.369782512163], axis: [-0.894427191, -0.4472135955, 0], link: [-0.0586811658558, 0.117362331712, -0.269782512163]}
      - {name: R2p, type: R, point: [0.05, 0.3, 0.1], axis: [0, 0, 1]}
    attachment: [0.05, 0, 0]
