# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  randomization:
    friction:
    - 0.6174360558900859
    - 0.6881639441099144
    latency_steps:
    - 0
    - 1
    mass:
    - 0.9359862474376711
    - 0.968458197006773
    motor_strength:
    - 0.893878468144947
    - 0.9035157614204701
not_randomised_in_training_yet:
- motor_no_load_speed
- rotor_inertia_scale
set:
- env.randomization.friction=[0.6174360558900859, 0.6881639441099144]
- env.randomization.mass=[0.9359862474376711, 0.968458197006773]
- env.randomization.motor_strength=[0.893878468144947, 0.9035157614204701]
- env.randomization.latency_steps=[0, 1]
