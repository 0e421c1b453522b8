"""The rclpy side: node support, QoS, conversions, the avoidance and trainer nodes.

Adapters and node shells only: each node is a thin shell around the ROS-free code of
:mod:`fuzzy_avoid.core`, :mod:`fuzzy_avoid.bag` and :mod:`fuzzy_avoid.training`, and
nothing here reaches up to the experiments, the plots or the applications (the demo is
:mod:`fuzzy_avoid.demo`). The shells of the simulator and teleop are ``sim_node.ros`` and
``teleop.ros``.
"""
