# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.005
    - 0.007
    friction:
    - 0.7240119489071923
    - 0.9214909478378912
    joint_friction:
    - 1.071822638639987
    - 1.4186835155606998
    latency_steps:
    - 0
    - 0
    mass:
    - 0.9564971319475055
    - 1.094523986015236
    motor_no_load_speed:
    - 50.20523993478754
    - 54.35212331296163
    motor_strength:
    - 1.0983633832311628
    - 1.109847607802784
    payload_mass:
    - 0.016969631799356844
    - 2.0169742664741372
    rotor_inertia:
    - 1.6890218137998332
    - 2.4457419613099276
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[1.0983633832311628, 1.109847607802784]
- env.randomization.motor_no_load_speed=[50.20523993478754, 54.35212331296163]
- env.randomization.mass=[0.9564971319475055, 1.094523986015236]
- env.randomization.rotor_inertia=[1.6890218137998332, 2.4457419613099276]
- env.randomization.friction=[0.7240119489071923, 0.9214909478378912]
- env.randomization.joint_friction=[1.071822638639987, 1.4186835155606998]
- env.randomization.command_latency=[0.005, 0.007]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.016969631799356844, 2.0169742664741372]
