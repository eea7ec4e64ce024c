# Tsai's 3-UPU (robots/3-upu.yaml) with its legs taken from URDF files, for tests/test_urdf.py:
# legs 1 and 2 from urdf/upu.urdf (chains from the base; leg 2 starts with a continuous joint),
# leg 3 from urdf/upu_leg3.urdf (a chain from the platform down to the base, placed with a
# position and an rpy). Each U is two revolute URDF joints merged. Its twin upu-yaml.yaml
# writes the same legs as YAML joints; both give the same attachments. Metres, radians.
gcasing: 1
name: 3-UPU from URDF
source: "Tsai 1996; Kanaan et al., Sec. V.A, Fig. 4 (test data)"
units: m
task: [x, y, z]
home: {x: 0, y: 0, z: 0.35}
legs:
  - name: leg1
    attachment: [0.15, 0, 0]  # platform frame: the loader checks the chain reaches it
    urdf:
      file: urdf/upu.urdf
      base_link: base_link
      tip_link: L1_tip
      configuration: {U1b_1: -0.40489178628508343, P1: 0.0807886552931954}
      actuated: [P1]
      merge:
        - {name: U1b, type: U, joints: [U1b_1, U1b_2]}
        - {name: U1p, type: U, joints: [U1p_1, U1p_2]}
  - name: leg2
    attachment: [-0.075, 0.1299038105676658, 0]  # platform frame: the loader checks the chain reaches it
    urdf:
      file: urdf/upu.urdf
      base_link: base_link
      tip_link: L2_tip
      configuration: {U2b_1: -0.40489178628508343, P2: 0.0807886552931954}
      actuated: [P2]
      merge:
        - {name: U2b, type: U, joints: [U2b_1, U2b_2]}
        - {name: U2p, type: U, joints: [U2p_1, U2p_2]}
  - name: leg3
    mount: platform
    attachment: [-0.15, -0.2598076211353315, 0]  # world frame (the leg is on the platform)
    urdf:
      file: urdf/upu_leg3.urdf
      base_link: platform
      tip_link: L3_ground
      placement: {position: [0, 0, 0.02], rpy: [0, 0, 4.1887902047863905]}
      configuration: {U3p_1: -0.40489178628508343, P3: 0.0807886552931954}
      actuated: [P3]
      merge:
        - {name: U3p, type: U, joints: [U3p_1, U3p_2]}
        - {name: U3b, type: U, joints: [U3b_1, U3b_2]}
