# Obstacle course 0 for Table VI: 0 obstacles between `start` and `goal`,
# straight distance 4.23 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2003); format: docs/worlds.md.
name: course_0
description: obstacle course with 0 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [5.23, 3.5]
