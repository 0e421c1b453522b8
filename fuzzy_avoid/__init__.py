"""fuzzy_avoid: fuzzy obstacle avoidance learned by supervised + reinforcement learning.

Subpackages in layers, each importing only from those below it (docs/design.md, "Layers"):
``core`` (the method, numpy only), ``files`` (rule-base JSON, FLL, checkpoints), ``bag``
(rosbag2/MCAP), ``training`` and ``plots``, ``experiments``, ``ros`` (the only one that
imports rclpy: the ``trainer`` and ``avoidance`` nodes, the demo) and ``cli``
(``fuzzy-avoid``).
"""

__version__ = "0.1.0"
