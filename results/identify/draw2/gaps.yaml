# identify: a campaign gap file over the identified terms' 95 % intervals (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.005
  - 0.007
  friction_scale:
  - 0.7945068934323903
  - 0.8853809137648146
  mass_scale:
  - 1.0575361914403345
  - 1.0942174722277167
  motor_no_load_speed:
  - 50.18548127330775
  - 54.37530349279242
  motor_strength:
  - 1.0982286132522316
  - 1.1099823670903668
  rotor_inertia_scale:
  - 1.7511846534135578
  - 2.418484275487365
