"""EFGCL recording: the robot side's MCAP stack (rosbag2's layout and rules): the recorder, its bag writer, replay,
repair, and the MCAP reading helpers the tools share. No simulator, no plotting, no policy."""
