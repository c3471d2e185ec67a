# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
driver:
  command_latency:
  - 0.020999999999999998
  - 0.023
  friction_scale:
  - 0.8398470257625001
  - 1.0689213222868221
  joint_friction_scale:
  - 2.2780382132798715
  - 3.0004194453279283
  mass_scale:
  - 0.9984220054024
  - 1.1650393000282009
  motor_no_load_speed:
  - 42.90120147036341
  - 46.415917136627904
  motor_strength:
  - 1.0323649620721291
  - 1.0430626896082036
  payload_mass:
  - 0.5014133888443892
  - 2.5014210227003035
  rotor_inertia_scale:
  - 1.5759264713621546
  - 2.2819913944548667
