# Obstacle course 9 for Table VI: 9 obstacles between `start` and `goal`,
# straight distance 8.4 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2012); format: docs/worlds.md.
name: course_9
description: obstacle course with 9 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
circles:
- [4.672, 3.659, 0.259]
- [6.342, 3.588, 0.304]
- [7.756, 4.9, 0.289]
polygons:
- - [8.186, 3.29]
  - [7.838, 3.748]
  - [7.533, 3.516]
  - [7.881, 3.058]
- - [3.122, 3.809]
  - [3.302, 3.359]
  - [3.6, 3.741]
- - [3.66, 1.844]
  - [3.705, 2.327]
  - [3.383, 2.356]
  - [3.339, 1.873]
- - [2.066, 3.507]
  - [1.927, 3.024]
  - [2.414, 3.148]
- - [2.659, 4.689]
  - [2.531, 5.196]
  - [2.194, 5.111]
  - [2.322, 4.604]
- - [4.795, 2.551]
  - [5.109, 1.961]
  - [5.46, 2.53]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [9.4, 3.5]
