# Obstacle course 3 for Table VI: 3 obstacles between `start` and `goal`,
# straight distance 5.3 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2006); format: docs/worlds.md.
name: course_3
description: obstacle course with 3 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
circles:
- [5.175, 4.305, 0.298]
polygons:
- - [4.104, 2.95]
  - [4.142, 3.637]
  - [3.685, 3.663]
  - [3.646, 2.976]
- - [2.262, 3.662]
  - [2.259, 3.213]
  - [2.648, 3.438]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [6.3, 3.5]
