# Laboratory L4 with the navigation task s1 -> g1 of the paper's Fig. 11 (and of the noise
# study, Table VII): desks, pillars and a partition between the start and the goal.
# Gaps between obstacles are >= 0.8 m. Units: metres; format: docs/worlds.md.
name: lab_l4
description: laboratory L4, navigation from s1 to g1 (Fig. 11)
bounds: [0.0, 0.0, 10.0, 7.0]
walls:
  - [2.6, 7.0, 2.6, 5.0]     # partition from the north wall
circles:
  - [3.0, 2.5, 0.4]          # pillar
  - [6.9, 4.4, 0.45]         # pillar
boxes:
  - [4.3, 3.1, 5.6, 3.9]     # desk
  - [7.6, 0.9, 9.2, 2.1]     # desk
  - [0.0, 3.4, 1.0, 4.6]     # cabinet against the west wall
polygons:
  - [[5.1, 5.2], [6.2, 5.5], [5.8, 6.2]]   # armchair
starts:
  s1: {x: 1.2, y: 1.2, theta_deg: 45}
goals:
  g1: [8.6, 5.8]
