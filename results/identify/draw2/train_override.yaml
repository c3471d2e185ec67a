# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  randomization:
    friction:
    - 0.7945068934323903
    - 0.8853809137648146
    latency_steps:
    - 0
    - 1
    mass:
    - 1.0575361914403345
    - 1.0942174722277167
    motor_strength:
    - 1.0982286132522316
    - 1.1099823670903668
not_randomised_in_training_yet:
- motor_no_load_speed
- rotor_inertia_scale
set:
- env.randomization.friction=[0.7945068934323903, 0.8853809137648146]
- env.randomization.mass=[1.0575361914403345, 1.0942174722277167]
- env.randomization.motor_strength=[1.0982286132522316, 1.1099823670903668]
- env.randomization.latency_steps=[0, 1]
