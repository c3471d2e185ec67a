# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
driver:
  command_latency:
  - 0.009000000000000001
  - 0.011
  friction_scale:
  - 0.7652601335114172
  - 0.9763811534723658
  joint_friction_scale:
  - 3.8559942070508817
  - 9.476770800729694
  mass_scale:
  - 0.994437041156548
  - 1.0800805928801533
  motor_no_load_speed:
  - 56.63719585284701
  - 61.37773663574284
  motor_strength:
  - 1.149785311461994
  - 1.1619327202812322
  payload_mass:
  - 0.0
  - 1.000128594006839
  rotor_inertia_scale:
  - 0.1914246108094985
  - 0.2776557897557408
