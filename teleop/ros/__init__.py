"""Teleop's rclpy shell: the node `ros2 run fuzzy_avoid teleop` starts, its raw-topic recorder tap.

Everything ROS-free (keys, terminal, screen, the scripted demonstrator) stays in :mod:`teleop`.
"""
