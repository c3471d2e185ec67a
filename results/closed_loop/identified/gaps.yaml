# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.011
  - 0.013000000000000001
  friction_scale:
  - 0.7861693292860474
  - 0.9546744781141434
  joint_friction_scale:
  - 0.0
  - 2.5192476266183927
  mass_scale:
  - 0.9605251471717526
  - 1.10330271348613
  motor_no_load_speed:
  - 36.9732177254271
  - 40.25416205804158
  motor_strength:
  - 0.9154320145482391
  - 0.9257094993866661
  payload_mass:
  - 0.0
  - 1.8641483718782044
