# The actuator-aware students' DAgger randomisation (issue 34, results/actuators.md: Jump, Lateral-flip):
# efgcl_train.distill.transfer_randomization with these on top, as the fine-tune drew them
# (results/actuators/{jump,lateral_flip}_finetune.yaml): a torque-speed line over 30-80 rad/s, the latency in s as the drivers
# have it, and the default campaign's payload and joint friction
sim_bridge:
  motor_no_load_speed: [30.0, 80.0]   # rad/s
  command_latency: [0.0, 0.02]        # s
  payload_mass: [0.0, 0.5]            # kg on the front trunk
  joint_friction_scale: [0.5, 2.0]
