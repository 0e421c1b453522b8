"""The simulator's rclpy shell: the node `ros2 run fuzzy_avoid sim_node` starts, its RViz markers.

Everything ROS-free (worlds, sonar ring, kinematics, batch stepping) stays in :mod:`sim_node`.
"""
