# identify: a campaign gap file over the identified terms' 95 % intervals (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.009000000000000001
  - 0.011
  friction_scale:
  - 0.6174360558900859
  - 0.6881639441099144
  mass_scale:
  - 0.9359862474376711
  - 0.968458197006773
  motor_no_load_speed:
  - 57.035455823444565
  - 61.87647833019753
  motor_strength:
  - 0.893878468144947
  - 0.9035157614204701
  rotor_inertia_scale:
  - 1.1171098879346575
  - 1.5428901120653422
