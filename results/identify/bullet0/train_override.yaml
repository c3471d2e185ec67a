# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  randomization:
    friction:
    - 1.1601841499411227
    - 1.2951954805960786
    latency_steps:
    - 0
    - 1
    mass:
    - 1.023609840854593
    - 1.0602718378665479
    motor_strength:
    - 1.149592437001045
    - 1.1621255945187203
not_randomised_in_training_yet:
- motor_no_load_speed
- rotor_inertia_scale
set:
- env.randomization.friction=[1.1601841499411227, 1.2951954805960786]
- env.randomization.mass=[1.023609840854593, 1.0602718378665479]
- env.randomization.motor_strength=[1.149592437001045, 1.1621255945187203]
- env.randomization.latency_steps=[0, 1]
