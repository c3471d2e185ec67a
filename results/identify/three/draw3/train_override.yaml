# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.015
    - 0.017
    friction:
    - 0.9706901888971206
    - 1.0822827284085241
    joint_friction:
    - 0.0
    - 2.4695108236514605
    latency_steps:
    - 0
    - 0
    mass:
    - 0.9921803667526768
    - 1.1249124029220054
    motor_no_load_speed:
    - 34.46780812581591
    - 38.47510279217831
    motor_strength:
    - 0.759163326480121
    - 0.7731934119760158
    payload_mass:
    - 0.0
    - 1.7063767987035277
    rotor_inertia:
    - 0.6985453480755002
    - 0.9662502460060163
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[0.759163326480121, 0.7731934119760158]
- env.randomization.motor_no_load_speed=[34.46780812581591, 38.47510279217831]
- env.randomization.mass=[0.9921803667526768, 1.1249124029220054]
- env.randomization.rotor_inertia=[0.6985453480755002, 0.9662502460060163]
- env.randomization.friction=[0.9706901888971206, 1.0822827284085241]
- env.randomization.command_latency=[0.015, 0.017]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.0, 1.7063767987035277]
- env.randomization.joint_friction=[0.0, 2.4695108236514605]
