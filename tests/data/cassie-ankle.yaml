# The ankle loop of example-parallel-robots' cassie_like leg (closedloop1 of its robot.yaml),
# for tests/test_continuity.py. Tarsus (the base; world = tarsus frame), foot (foot_2, the
# platform; platform frame = foot_2 frame), the ankle motor's crank (servo_gauche) and the
# plantar rod from the crank to the foot. Leg "ankle": tarsus -> free_ankle -> foot_2, rigid
# end. Leg "plantar": tarsus -> motor_ankle (actuated, as in robot.yaml's name_mot) ->
# servo_gauche -> two revolutes of its ball joint (merged into a U) -> servo_gauche_int2_1,
# meeting the foot through a spherical joint at the centre of the foot-side ball joint
# (origin of joint foot_2_half_planta_rode_2_rev0, in the foot_2 frame). As for the knee
# loop, the rod's two welded halves (closedloop1_A/B, type 6d) become one rod and its idle
# spin (the third revolute of the crank-side ball) is left out. Configuration: the closed
# one with motor_ankle = 0 (free_ankle = -0.02826, crank ball -1.6316, 0.8260; found by
# closing closedloop1 with Pinocchio), rod length 0.35 m. Home = reference: the foot pose in
# the tarsus frame there; both ankle axes are along the tarsus z, task [rz]. Its ankle leg
# holds five constraint wrenches. Metres, radians.
gcasing: 1
name: Cassie-like ankle loop (tarsus, foot, ankle motor, plantar rod)
source: "Gepetto/example-parallel-robots 52e64b31c2ef, robots/cassie_like/robot.urdf and robot.yaml (closedloop1)"
units: m
task: [rz]
home: {x: -0.4081732156087859, y: -0.04005199999999964, rz: 3.015413311107694}
legs:
  - name: ankle
    urdf:
      file: example-parallel-robots/cassie_like/robot.urdf
      base_link: tarsus
      tip_link: foot_2
      configuration: {free_ankle: -0.028264596784031416}
  - name: plantar
    end: spherical
    attachment: [-0.04472118365494954, 0.03246559565910201, 0.0047499999999999765]
    urdf:
      file: example-parallel-robots/cassie_like/robot.urdf
      base_link: tarsus
      tip_link: servo_gauche_int2_1
      tip_point: [0, 0, -0.35]  # the far ball centre, along the rod: 0.35 m below servo_gauche_int2_1's origin
      configuration: {servo_gauche_half_planta_rode_rev0: -1.6315866958990828, servo_gauche_half_planta_rode_rev1: 0.8260248265579776}
      actuated: [motor_ankle]
      merge:
        - {name: plantar_U, type: U, joints: [servo_gauche_half_planta_rode_rev0, servo_gauche_half_planta_rode_rev1]}
