"""The method, numpy only: the paper's fuzzy system, its learners, sensing and the navigator.

Nothing here imports rclpy, matplotlib or a bag library, so the same code runs in-process
(batch experiments, tests) and inside the ROS nodes.  See docs/design.md for the layers.
"""
