# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.005
    - 0.007
    friction:
    - 0.7799461465771096
    - 0.8690391807988893
    joint_friction:
    - 0.0
    - 3.239835602654626
    latency_steps:
    - 0
    - 0
    mass:
    - 0.9441479243525295
    - 1.0981317752885564
    motor_no_load_speed:
    - 50.142755997199444
    - 54.306971772141424
    motor_strength:
    - 1.0985924809076788
    - 1.1101503359806373
    payload_mass:
    - 0.0
    - 2.1104152944644667
    rotor_inertia:
    - 1.7329067492675594
    - 2.393144400660305
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[1.0985924809076788, 1.1101503359806373]
- env.randomization.motor_no_load_speed=[50.142755997199444, 54.306971772141424]
- env.randomization.mass=[0.9441479243525295, 1.0981317752885564]
- env.randomization.rotor_inertia=[1.7329067492675594, 2.393144400660305]
- env.randomization.friction=[0.7799461465771096, 0.8690391807988893]
- env.randomization.command_latency=[0.005, 0.007]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.0, 2.1104152944644667]
- env.randomization.joint_friction=[0.0, 3.239835602654626]
