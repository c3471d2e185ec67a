# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.020999999999999998
    - 0.023
    friction:
    - 0.8828271873809269
    - 0.9838428624577068
    joint_friction:
    - 0.0
    - 9.843345926731585
    latency_steps:
    - 0
    - 0
    mass:
    - 1.0207772293831776
    - 1.1669980948278988
    motor_no_load_speed:
    - 42.85558240939866
    - 46.37689725141414
    motor_strength:
    - 1.0329557510616452
    - 1.0437073470195286
    payload_mass:
    - 0.0
    - 1.9287058058235285
    rotor_inertia:
    - 1.512576532591708
    - 2.0889855409499702
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[1.0329557510616452, 1.0437073470195286]
- env.randomization.motor_no_load_speed=[42.85558240939866, 46.37689725141414]
- env.randomization.mass=[1.0207772293831776, 1.1669980948278988]
- env.randomization.rotor_inertia=[1.512576532591708, 2.0889855409499702]
- env.randomization.friction=[0.8828271873809269, 0.9838428624577068]
- env.randomization.command_latency=[0.020999999999999998, 0.023]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.0, 1.9287058058235285]
- env.randomization.joint_friction=[0.0, 9.843345926731585]
