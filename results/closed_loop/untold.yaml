# The closed loop's third fine-tune (results/closed_loop.md, section 7): identify's identified terms over their 95 %
# intervals, as its gaps.yaml has them, and the two terms it named not identified (results/closed_loop/identified/
# identified.json) drawn over the intervals the recordings leave them, instead of held at nominal: the payload on
# the front trunk (0-1.86 kg) and the joints' Coulomb friction (0-2.52x). The identified total mass (19.15-19.86 kg)
# says how much the robot weighs, not where: with the payload's share free, the links' scale spans what the total
# leaves them, (19.15 - 1.86) / 18.0 to 19.86 / 18.0.
sim_bridge:
  motor_strength: [0.9154, 0.9257]
  motor_no_load_speed: [36.97, 40.25]
  command_latency: [0.011, 0.013]
  friction_scale: [0.786, 0.955]
  mass_scale: [0.961, 1.103]
  payload_mass: [0.0, 1.86]
  joint_friction_scale: [0.0, 2.52]
