# identify: a campaign gap file over the identified terms' 95 % intervals (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.015
  - 0.017
  friction_scale:
  - 1.0374612971353951
  - 1.1559218214639537
  mass_scale:
  - 1.0799864888452104
  - 1.1173527336627616
  motor_no_load_speed:
  - 31.947195097650145
  - 34.56320199372485
  motor_strength:
  - 0.78438060606016
  - 0.7925296743965856
  rotor_inertia_scale:
  - 0.4718391635845844
  - 0.6516124532462981
