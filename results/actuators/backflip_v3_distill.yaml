# Backflip v3's DAgger randomisation (results/actuators.md, session 24): efgcl_train.distill.transfer_randomization
# with these on top, as backflip_finetune_v3.yaml drew them: the line over 30-80 rad/s, the latency in s, and the
# closed loop's untold payload and joint friction (results/closed_loop/untold.yaml)
sim_bridge:
  motor_no_load_speed: [30.0, 80.0]   # rad/s
  command_latency: [0.0, 0.02]        # s
  payload_mass: [0.0, 1.9]            # kg on the front trunk
  joint_friction_scale: [0.0, 2.5]
