# The knee loop of example-parallel-robots' cassie_like leg (closedloop2 of its robot.yaml),
# for tests/test_continuity.py. Thigh (tigh, the base; world = tigh frame), shin, tarsus (the
# platform; platform frame = tarsus frame) and the Achilles rod from the thigh to the tarsus.
# Leg "knee": tigh -> motor_knee (actuated, as in robot.yaml's name_mot) -> shin -> free_knee
# -> tarsus, rigid end. Leg "achilles": the rod, tigh -> two revolutes of its thigh-side ball
# joint (merged into a U) -> tigh_int2_4, meeting the tarsus through a spherical joint at the
# centre of the tarsus-side ball joint (origin of joint tarsus_half_hachil_rode_rev0, given in
# the tarsus frame). The URDF splits the rod into two halves welded at closedloop2_A/B
# (type 6d) with a ball joint at each end; the third revolute of the thigh-side ball (its
# axis is the rod's) is the rod's idle spin and is left out. The URDF is not closed at q = 0:
# the configuration is the closed one with motor_knee = 0 (free_knee = 0.4586, thigh ball
# 1.4403, -0.7867; found by closing closedloop2 with Pinocchio), where the two ball centres
# are 0.502 m apart, the rod's length. Home = reference: the tarsus pose in the thigh frame
# there. Both knee axes are along the thigh's z: the tarsus moves in a plane, task [rz].
# Its knee leg holds four constraint wrenches (two couples, two forces). Metres, radians.
gcasing: 1
name: Cassie-like knee loop (thigh, shin, tarsus, Achilles rod)
source: "Gepetto/example-parallel-robots 52e64b31c2ef, robots/cassie_like/robot.urdf and robot.yaml (closedloop2)"
units: m
task: [rz]
home: {x: 0.48225464417030905, y: 0.344371483557905, z: 0.025, rz: 2.9227755704302494}
legs:
  - name: knee
    urdf:
      file: example-parallel-robots/cassie_like/robot.urdf
      base_link: tigh
      tip_link: tarsus
      configuration: {free_knee: 0.45856026586416476}
      actuated: [motor_knee]
  - name: achilles
    end: spherical
    attachment: [0.12533558857838412, 0.02058906777297964, 0]
    urdf:
      file: example-parallel-robots/cassie_like/robot.urdf
      base_link: tigh
      tip_link: tigh_int2_4
      tip_point: [0, 0, -0.502]  # the far ball centre, along the rod: 0.502 m below tigh_int2_4's origin
      configuration: {tigh_half_hachil_rode_2_rev0: 1.4402666406040734, tigh_half_hachil_rode_2_rev1: -0.7867251260562893}
      merge:
        - {name: achilles_U, type: U, joints: [tigh_half_hachil_rode_2_rev0, tigh_half_hachil_rode_2_rev1]}
