# identify: a campaign gap file over the identified terms' 95 % intervals (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.020999999999999998
  - 0.023
  friction_scale:
  - 0.931918638644984
  - 1.0388775774199508
  mass_scale:
  - 1.1146339388894937
  - 1.1534995606388492
  motor_no_load_speed:
  - 42.89408300842843
  - 46.42425135702557
  motor_strength:
  - 1.0322874173388497
  - 1.0431402372060854
  rotor_inertia_scale:
  - 1.847625702354316
  - 2.5538208591187876
