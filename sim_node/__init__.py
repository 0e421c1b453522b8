"""The 2-D simulator of the paper's robot: worlds, 24-sonar ring, kinematics -- and its node.

The library (worlds, sonar geometry, robot, batch stepping) is numpy only; ``sim_node.ros``
holds the rclpy shell (its node, its RViz markers) that `ros2 run fuzzy_avoid sim_node` starts.
"""
