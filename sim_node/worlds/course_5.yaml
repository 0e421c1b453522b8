# Obstacle course 5 for Table VI: 5 obstacles between `start` and `goal`,
# straight distance 6.55 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2008); format: docs/worlds.md.
name: course_5
description: obstacle course with 5 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
circles:
- [4.411, 3.53, 0.255]
- [5.116, 2.301, 0.285]
polygons:
- - [3.29, 3.242]
  - [2.847, 3.684]
  - [2.553, 3.389]
  - [2.995, 2.947]
- - [5.68, 3.712]
  - [6.14, 3.206]
  - [6.345, 3.859]
- - [3.016, 4.713]
  - [3.565, 4.721]
  - [3.56, 5.087]
  - [3.011, 5.079]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [7.55, 3.5]
