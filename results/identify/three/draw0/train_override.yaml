# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.013000000000000001
    - 0.015
    friction:
    - 0.9693662202656198
    - 1.0800449974071633
    joint_friction:
    - 0.0
    - 5.080191489660548
    latency_steps:
    - 0
    - 0
    mass:
    - 0.8078401976765613
    - 0.9308184340419121
    motor_no_load_speed:
    - 44.54105162451764
    - 48.22955525905479
    motor_strength:
    - 0.8675495038192812
    - 0.876795923891785
    payload_mass:
    - 0.0
    - 1.653369934364499
    rotor_inertia:
    - 0.6593716288404811
    - 0.9105689621036327
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[0.8675495038192812, 0.876795923891785]
- env.randomization.motor_no_load_speed=[44.54105162451764, 48.22955525905479]
- env.randomization.mass=[0.8078401976765613, 0.9308184340419121]
- env.randomization.rotor_inertia=[0.6593716288404811, 0.9105689621036327]
- env.randomization.friction=[0.9693662202656198, 1.0800449974071633]
- env.randomization.command_latency=[0.013000000000000001, 0.015]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.0, 1.653369934364499]
- env.randomization.joint_friction=[0.0, 5.080191489660548]
