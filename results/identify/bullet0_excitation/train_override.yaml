# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.009000000000000001
    - 0.011
    friction:
    - 0.7652601335114172
    - 0.9763811534723658
    joint_friction:
    - 3.8559942070508817
    - 9.476770800729694
    latency_steps:
    - 0
    - 0
    mass:
    - 0.994437041156548
    - 1.0800805928801533
    motor_no_load_speed:
    - 56.63719585284701
    - 61.37773663574284
    motor_strength:
    - 1.149785311461994
    - 1.1619327202812322
    payload_mass:
    - 0.0
    - 1.000128594006839
    rotor_inertia:
    - 0.1914246108094985
    - 0.2776557897557408
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[1.149785311461994, 1.1619327202812322]
- env.randomization.motor_no_load_speed=[56.63719585284701, 61.37773663574284]
- env.randomization.mass=[0.994437041156548, 1.0800805928801533]
- env.randomization.rotor_inertia=[0.1914246108094985, 0.2776557897557408]
- env.randomization.friction=[0.7652601335114172, 0.9763811534723658]
- env.randomization.joint_friction=[3.8559942070508817, 9.476770800729694]
- env.randomization.command_latency=[0.009000000000000001, 0.011]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.0, 1.000128594006839]
