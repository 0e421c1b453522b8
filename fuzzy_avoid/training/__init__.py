"""Training sessions (ROS-free): the trainer node's core, and reinforcement learning in-process."""
