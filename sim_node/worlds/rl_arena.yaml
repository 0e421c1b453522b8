# A cluttered arena like the paper's Fig. 9, for reinforcement learning (§V-B): the robot
# starts at (4.6 m, 2.6 m, 90 deg), passes O1 on its right and O2 on its left and meets O3
# ahead; the opening between O1 and O4 and the loops around O6 are there too.
# Gaps between obstacles are >= 0.8 m. Units: metres; format: docs/worlds.md.
name: rl_arena
description: cluttered arena like Fig. 9, start (4.6, 2.6, 90 deg)
bounds: [0.0, 0.0, 10.0, 8.0]
circles:
  - [5.5, 3.8, 0.5]          # O1
  - [8.2, 5.6, 0.6]          # O5
  - [2.0, 1.9, 0.55]         # O6
  - [8.8, 1.2, 0.4]          # O9
boxes:
  - [2.4, 4.6, 3.7, 5.6]     # O2
  - [6.9, 1.9, 7.8, 3.4]     # O4
  - [0.0, 3.5, 0.9, 4.4]     # O8 (against the wall)
polygons:
  - [[4.2, 6.3], [5.4, 6.1], [5.8, 6.9], [4.6, 7.2]]   # O3
  - [[1.1, 6.1], [2.3, 6.5], [1.5, 7.2]]               # O7
  - [[6.6, 7.0], [7.6, 7.2], [7.2, 8.0], [6.4, 8.0]]   # O10 (against the wall)
starts:
  start: {x: 4.6, y: 2.6, theta_deg: 90}
  s2: {x: 8.0, y: 4.2, theta_deg: 180}
  s3: {x: 1.5, y: 5.2, theta_deg: -90}
