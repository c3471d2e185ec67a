# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  randomization:
    friction:
    - 0.9950745221642756
    - 1.10870061810974
    latency_steps:
    - 0
    - 1
    mass:
    - 0.8915282023199234
    - 0.9223734780052095
    motor_strength:
    - 0.8669780054868561
    - 0.8763592000394973
not_randomised_in_training_yet:
- motor_no_load_speed
- rotor_inertia_scale
set:
- env.randomization.friction=[0.9950745221642756, 1.10870061810974]
- env.randomization.mass=[0.8915282023199234, 0.9223734780052095]
- env.randomization.motor_strength=[0.8669780054868561, 0.8763592000394973]
- env.randomization.latency_steps=[0, 1]
