# identify: the training randomisation around the identified values (train --set env.randomization.*)
env:
  randomization:
    friction:
    - 0.931918638644984
    - 1.0388775774199508
    latency_steps:
    - 1
    - 2
    mass:
    - 1.1146339388894937
    - 1.1534995606388492
    motor_strength:
    - 1.0322874173388497
    - 1.0431402372060854
not_randomised_in_training_yet:
- motor_no_load_speed
- rotor_inertia_scale
set:
- env.randomization.friction=[0.931918638644984, 1.0388775774199508]
- env.randomization.mass=[1.1146339388894937, 1.1534995606388492]
- env.randomization.motor_strength=[1.0322874173388497, 1.0431402372060854]
- env.randomization.latency_steps=[1, 2]
