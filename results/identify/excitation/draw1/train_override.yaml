# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.009000000000000001
    - 0.011
    friction:
    - 0.5881081940763242
    - 0.7485145653776042
    joint_friction:
    - 1.1856482586381494
    - 1.5901015032771
    latency_steps:
    - 0
    - 0
    mass:
    - 0.7991053938979064
    - 0.9617329009751067
    motor_no_load_speed:
    - 57.06757340571991
    - 61.83872166735068
    motor_strength:
    - 0.8939888040430684
    - 0.903405425446314
    payload_mass:
    - 0.5165604224081801
    - 2.516563721161199
    rotor_inertia:
    - 1.1485090766416812
    - 1.6630444075725825
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[0.8939888040430684, 0.903405425446314]
- env.randomization.motor_no_load_speed=[57.06757340571991, 61.83872166735068]
- env.randomization.mass=[0.7991053938979064, 0.9617329009751067]
- env.randomization.rotor_inertia=[1.1485090766416812, 1.6630444075725825]
- env.randomization.friction=[0.5881081940763242, 0.7485145653776042]
- env.randomization.joint_friction=[1.1856482586381494, 1.5901015032771]
- env.randomization.command_latency=[0.009000000000000001, 0.011]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.5165604224081801, 2.516563721161199]
