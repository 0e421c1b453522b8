# Obstacle course 4 for Table VI: 4 obstacles between `start` and `goal`,
# straight distance 5.95 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2007); format: docs/worlds.md.
name: course_4
description: obstacle course with 4 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
circles:
- [5.597, 3.69, 0.252]
- [2.449, 2.557, 0.271]
polygons:
- - [3.779, 3.758]
  - [3.137, 3.931]
  - [3.021, 3.503]
  - [3.664, 3.33]
- - [2.361, 4.509]
  - [1.834, 4.808]
  - [1.842, 4.202]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [6.95, 3.5]
