# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.015
    - 0.017
    friction:
    - 0.9623597521240126
    - 1.224834505605986
    joint_friction:
    - 1.7561951553980617
    - 2.3666725440694463
    latency_steps:
    - 0
    - 0
    mass:
    - 1.0069537610246995
    - 1.1068552365177926
    motor_no_load_speed:
    - 31.94949622848536
    - 34.560509060709826
    motor_strength:
    - 0.784410118154834
    - 0.7925001606208399
    payload_mass:
    - 0.0
    - 1.3255318738291826
    rotor_inertia:
    - 0.5748952559197084
    - 0.8324557940032801
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[0.784410118154834, 0.7925001606208399]
- env.randomization.motor_no_load_speed=[31.94949622848536, 34.560509060709826]
- env.randomization.mass=[1.0069537610246995, 1.1068552365177926]
- env.randomization.rotor_inertia=[0.5748952559197084, 0.8324557940032801]
- env.randomization.friction=[0.9623597521240126, 1.224834505605986]
- env.randomization.joint_friction=[1.7561951553980617, 2.3666725440694463]
- env.randomization.command_latency=[0.015, 0.017]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.0, 1.3255318738291826]
