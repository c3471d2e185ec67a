# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
driver:
  command_latency:
  - 0.005
  - 0.007
  friction_scale:
  - 0.7240119489071923
  - 0.9214909478378912
  joint_friction_scale:
  - 1.071822638639987
  - 1.4186835155606998
  mass_scale:
  - 0.9564971319475055
  - 1.094523986015236
  motor_no_load_speed:
  - 50.20523993478754
  - 54.35212331296163
  motor_strength:
  - 1.0983633832311628
  - 1.109847607802784
  payload_mass:
  - 0.016969631799356844
  - 2.0169742664741372
  rotor_inertia_scale:
  - 1.6890218137998332
  - 2.4457419613099276
