# Obstacle course 6 for Table VI: 6 obstacles between `start` and `goal`,
# straight distance 7.25 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2009); format: docs/worlds.md.
name: course_6
description: obstacle course with 6 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
circles:
- [2.475, 3.341, 0.388]
- [4.53, 3.532, 0.247]
polygons:
- - [7.088, 3.346]
  - [7.099, 4.146]
  - [6.566, 4.153]
  - [6.555, 3.354]
- - [3.446, 2.274]
  - [3.89, 1.672]
  - [4.185, 2.359]
- - [4.861, 4.597]
  - [5.108, 5.038]
  - [4.814, 5.203]
  - [4.567, 4.762]
- - [5.352, 2.875]
  - [4.988, 2.314]
  - [5.656, 2.282]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [8.25, 3.5]
