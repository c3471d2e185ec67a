# identify: a campaign gap file over the identified terms' 95 % intervals (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.009000000000000001
  - 0.011
  friction_scale:
  - 1.1601841499411227
  - 1.2951954805960786
  mass_scale:
  - 1.023609840854593
  - 1.0602718378665479
  motor_no_load_speed:
  - 56.594855197001955
  - 61.427538361297195
  motor_strength:
  - 1.149592437001045
  - 1.1621255945187203
  rotor_inertia_scale:
  - 0.2881431030152894
  - 0.3986626556117974
