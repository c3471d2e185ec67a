# identify: a campaign gap file over the identified terms' 95 % intervals (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.013000000000000001
  - 0.015
  friction_scale:
  - 0.9950745221642756
  - 1.10870061810974
  mass_scale:
  - 0.8915282023199234
  - 0.9223734780052095
  motor_no_load_speed:
  - 44.61860268037914
  - 48.32433159105097
  motor_strength:
  - 0.8669780054868561
  - 0.8763592000394973
  rotor_inertia_scale:
  - 0.7393271467210514
  - 1.0209933345204252
