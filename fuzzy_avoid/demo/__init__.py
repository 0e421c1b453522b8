"""The end-to-end demo (`make demo`, `fuzzy-avoid demo`), an application on top of the nodes.

It starts the executables as processes (:mod:`~fuzzy_avoid.demo.launcher`), watches them over
ROS (:mod:`~fuzzy_avoid.demo.observer`) and measures and draws with the experiments and plots
(:mod:`~fuzzy_avoid.demo.pipeline`), so it sits above :mod:`fuzzy_avoid.ros`, which holds
adapters and node shells only.
"""
