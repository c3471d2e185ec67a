# identify: a campaign gap file over the identified terms' 95 % intervals (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.013000000000000001
  - 0.015
  friction_scale:
  - 0.9662865103235867
  - 1.076614088298188
  mass_scale:
  - 0.8996250177526081
  - 0.9307476814499215
  motor_no_load_speed:
  - 44.54047353126895
  - 48.22827162442628
  motor_strength:
  - 0.867562611773727
  - 0.8768045697487026
  rotor_inertia_scale:
  - 0.6736171164846841
  - 0.9302403069986115
