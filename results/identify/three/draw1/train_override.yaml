# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.009000000000000001
    - 0.011
    friction:
    - 0.6376865456524324
    - 0.7105262347070759
    joint_friction:
    - 0.0
    - 3.1032721756693995
    latency_steps:
    - 0
    - 0
    mass:
    - 0.8107592683418249
    - 0.9659626956727023
    motor_no_load_speed:
    - 56.92601427342763
    - 61.7192383860794
    motor_strength:
    - 0.894445909726593
    - 0.9039281320906348
    payload_mass:
    - 0.0
    - 2.211791290914281
    rotor_inertia:
    - 1.1664360771620144
    - 1.6108427878603935
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[0.894445909726593, 0.9039281320906348]
- env.randomization.motor_no_load_speed=[56.92601427342763, 61.7192383860794]
- env.randomization.mass=[0.8107592683418249, 0.9659626956727023]
- env.randomization.rotor_inertia=[1.1664360771620144, 1.6108427878603935]
- env.randomization.friction=[0.6376865456524324, 0.7105262347070759]
- env.randomization.command_latency=[0.009000000000000001, 0.011]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.0, 2.211791290914281]
- env.randomization.joint_friction=[0.0, 3.1032721756693995]
