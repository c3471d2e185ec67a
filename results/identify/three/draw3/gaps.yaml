# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.015
  - 0.017
  friction_scale:
  - 0.9706901888971206
  - 1.0822827284085241
  joint_friction_scale:
  - 0.0
  - 2.4695108236514605
  mass_scale:
  - 0.9921803667526768
  - 1.1249124029220054
  motor_no_load_speed:
  - 34.46780812581591
  - 38.47510279217831
  motor_strength:
  - 0.759163326480121
  - 0.7731934119760158
  payload_mass:
  - 0.0
  - 1.7063767987035277
  rotor_inertia_scale:
  - 0.6985453480755002
  - 0.9662502460060163
