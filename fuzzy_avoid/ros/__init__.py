"""The rclpy side: node support, QoS, conversions, the avoidance and trainer nodes, the demo.

The only package of ``fuzzy_avoid`` that imports rclpy; each node is a thin shell around the
ROS-free code of :mod:`fuzzy_avoid.core`, :mod:`fuzzy_avoid.bag` and :mod:`fuzzy_avoid.training`.
"""
