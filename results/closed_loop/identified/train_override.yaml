# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.011
    - 0.013000000000000001
    friction:
    - 0.7861693292860474
    - 0.9546744781141434
    joint_friction:
    - 0.0
    - 2.5192476266183927
    latency_steps:
    - 0
    - 0
    mass:
    - 0.9605251471717526
    - 1.10330271348613
    motor_no_load_speed:
    - 36.9732177254271
    - 40.25416205804158
    motor_strength:
    - 0.9154320145482391
    - 0.9257094993866661
    payload_mass:
    - 0.0
    - 1.8641483718782044
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[0.9154320145482391, 0.9257094993866661]
- env.randomization.motor_no_load_speed=[36.9732177254271, 40.25416205804158]
- env.randomization.mass=[0.9605251471717526, 1.10330271348613]
- env.randomization.friction=[0.7861693292860474, 0.9546744781141434]
- env.randomization.command_latency=[0.011, 0.013000000000000001]
- env.randomization.payload_mass=[0.0, 1.8641483718782044]
- env.randomization.joint_friction=[0.0, 2.5192476266183927]
- env.randomization.latency_steps=[0, 0]
