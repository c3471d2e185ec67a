# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  randomization:
    friction:
    - 0.9662865103235867
    - 1.076614088298188
    latency_steps:
    - 0
    - 1
    mass:
    - 0.8996250177526081
    - 0.9307476814499215
    motor_strength:
    - 0.867562611773727
    - 0.8768045697487026
not_randomised_in_training_yet:
- motor_no_load_speed
- rotor_inertia_scale
set:
- env.randomization.friction=[0.9662865103235867, 1.076614088298188]
- env.randomization.mass=[0.8996250177526081, 0.9307476814499215]
- env.randomization.motor_strength=[0.867562611773727, 0.8768045697487026]
- env.randomization.latency_steps=[0, 1]
