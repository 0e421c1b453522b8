# Obstacle course 1 for Table VI: 1 obstacles between `start` and `goal`,
# straight distance 4.45 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2004); format: docs/worlds.md.
name: course_1
description: obstacle course with 1 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
circles:
- [2.591, 3.445, 0.34]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [5.45, 3.5]
