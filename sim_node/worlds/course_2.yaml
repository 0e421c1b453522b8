# Obstacle course 2 for Table VI: 2 obstacles between `start` and `goal`,
# straight distance 4.75 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2005); format: docs/worlds.md.
name: course_2
description: obstacle course with 2 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
circles:
- [3.366, 3.674, 0.322]
polygons:
- - [2.411, 4.345]
  - [1.907, 4.874]
  - [1.554, 4.538]
  - [2.058, 4.009]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [5.75, 3.5]
