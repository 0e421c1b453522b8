"""fuzzy_avoid: fuzzy obstacle avoidance learned by supervised + reinforcement learning.

The method (fuzzy system, learners, sensing, navigator, bag I/O) is plain numpy; the ROS 2
nodes (`trainer`, `avoidance`) are thin rclpy shells around it.
"""

__version__ = "0.1.0"
