# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.013000000000000001
    - 0.015
    friction:
    - 0.900035588751032
    - 1.1455068846465415
    joint_friction:
    - 1.5938942402067777
    - 2.0910092859954386
    latency_steps:
    - 0
    - 0
    mass:
    - 0.8436904299462651
    - 0.9263769361374911
    motor_no_load_speed:
    - 44.633028408688766
    - 48.31002857491766
    motor_strength:
    - 0.8670796025909568
    - 0.8762286152031411
    payload_mass:
    - 0.0
    - 1.0927997543794685
    rotor_inertia:
    - 0.6296628215068105
    - 0.911746647467361
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[0.8670796025909568, 0.8762286152031411]
- env.randomization.motor_no_load_speed=[44.633028408688766, 48.31002857491766]
- env.randomization.mass=[0.8436904299462651, 0.9263769361374911]
- env.randomization.rotor_inertia=[0.6296628215068105, 0.911746647467361]
- env.randomization.friction=[0.900035588751032, 1.1455068846465415]
- env.randomization.joint_friction=[1.5938942402067777, 2.0910092859954386]
- env.randomization.command_latency=[0.013000000000000001, 0.015]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.0, 1.0927997543794685]
