# Obstacle course 8 for Table VI: 8 obstacles between `start` and `goal`,
# straight distance 8.05 m, gaps >= 0.8 m.  Written by
# `python -m sim_node.courses` (seed 2011); format: docs/worlds.md.
name: course_8
description: obstacle course with 8 obstacles between start and goal (Table VI)
bounds: [0.0, 0.0, 11.0, 7.0]
circles:
- [7.409, 3.467, 0.276]
- [5.97, 3.491, 0.256]
- [8.318, 4.9, 0.24]
polygons:
- - [4.068, 3.236]
  - [3.768, 3.542]
  - [3.564, 3.342]
  - [3.864, 3.036]
- - [2.574, 3.517]
  - [2.018, 3.766]
  - [2.084, 3.161]
- - [6.048, 2.142]
  - [5.646, 2.326]
  - [5.523, 2.058]
  - [5.926, 1.874]
- - [5.085, 5.214]
  - [4.786, 4.757]
  - [5.331, 4.73]
- - [2.387, 4.644]
  - [2.616, 5.004]
  - [2.377, 5.156]
  - [2.148, 4.796]
starts:
  start: {x: 1.0, y: 3.5, theta_deg: 0}
goals:
  goal: [9.05, 3.5]
