# Obstacle course 7 for Table VI: 7 obstacles between `start` and `goal`,
# straight distance 7.6 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2010); format: docs/worlds.md.
name: course_7
description: obstacle course with 7 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
circles:
- [2.888, 3.245, 0.375]
- [7.021, 3.856, 0.364]
- [4.04, 2.1, 0.319]
polygons:
- - [6.023, 2.823]
  - [5.822, 3.55]
  - [5.337, 3.416]
  - [5.539, 2.689]
- - [7.352, 2.384]
  - [7.33, 1.936]
  - [7.728, 2.143]
- - [2.969, 4.556]
  - [3.505, 4.826]
  - [3.325, 5.183]
  - [2.789, 4.913]
- - [4.76, 4.017]
  - [4.064, 4.059]
  - [4.379, 3.437]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [8.6, 3.5]
