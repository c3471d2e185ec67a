"""The engine-agnostic simulated KLEIYN driver: the shared driver model and its ROS 2 node shell."""
