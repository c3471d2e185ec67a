# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    command_latency:
    - 0.020999999999999998
    - 0.023
    friction:
    - 0.8398470257625001
    - 1.0689213222868221
    joint_friction:
    - 2.2780382132798715
    - 3.0004194453279283
    latency_steps:
    - 0
    - 0
    mass:
    - 0.9984220054024
    - 1.1650393000282009
    motor_no_load_speed:
    - 42.90120147036341
    - 46.415917136627904
    motor_strength:
    - 1.0323649620721291
    - 1.0430626896082036
    payload_mass:
    - 0.5014133888443892
    - 2.5014210227003035
    rotor_inertia:
    - 1.5759264713621546
    - 2.2819913944548667
not_randomised_in_training: []
set:
- env.actuator="driver"
- env.physics_rate_hz=1000.0
- env.randomization.motor_strength=[1.0323649620721291, 1.0430626896082036]
- env.randomization.motor_no_load_speed=[42.90120147036341, 46.415917136627904]
- env.randomization.mass=[0.9984220054024, 1.1650393000282009]
- env.randomization.rotor_inertia=[1.5759264713621546, 2.2819913944548667]
- env.randomization.friction=[0.8398470257625001, 1.0689213222868221]
- env.randomization.joint_friction=[2.2780382132798715, 3.0004194453279283]
- env.randomization.command_latency=[0.020999999999999998, 0.023]
- env.randomization.latency_steps=[0, 0]
- env.randomization.payload_mass=[0.5014133888443892, 2.5014210227003035]
