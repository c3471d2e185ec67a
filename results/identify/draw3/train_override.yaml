# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  randomization:
    friction:
    - 1.0374612971353951
    - 1.1559218214639537
    latency_steps:
    - 0
    - 1
    mass:
    - 1.0799864888452104
    - 1.1173527336627616
    motor_strength:
    - 0.78438060606016
    - 0.7925296743965856
not_randomised_in_training_yet:
- motor_no_load_speed
- rotor_inertia_scale
set:
- env.randomization.friction=[1.0374612971353951, 1.1559218214639537]
- env.randomization.mass=[1.0799864888452104, 1.1173527336627616]
- env.randomization.motor_strength=[0.78438060606016, 0.7925296743965856]
- env.randomization.latency_steps=[0, 1]
