"""Everything about rosbag2 bags (metadata.yaml + MCAP): reading, writing, inspecting, repairing.

The only package that imports ``mcap`` and ``rosbags``.  Demonstration pairs are decoded here
and paired by :mod:`fuzzy_avoid.core.pairing`, the paper's §IV rule.
"""
