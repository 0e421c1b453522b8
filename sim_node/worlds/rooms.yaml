# A lab floor with three rooms L1-L3 above a corridor: where the operator (or the scripted
# demonstrator) drives to record supervised-learning demonstrations (paper §IV, Fig. 7a).
# Doorways are >= 1.3 m and corridor passages >= 1.0 m, so a robot at 0.15 m/s can drive
# for thousands of steps. Units: metres; format: docs/worlds.md.
name: rooms
description: lab floor, rooms L1-L3 above a corridor
bounds: [0.0, 0.0, 14.0, 9.0]
walls:
  # corridor wall (y = 3) with one doorway into each room
  - [0.0, 3.0, 1.8, 3.0]
  - [3.2, 3.0, 6.2, 3.0]
  - [7.6, 3.0, 10.6, 3.0]
  - [12.0, 3.0, 14.0, 3.0]
  # L1 | L2 divider (x = 4.6), inner door at y 6.6-7.9
  - [4.6, 3.0, 4.6, 6.6]
  - [4.6, 7.9, 4.6, 9.0]
  # L2 | L3 divider (x = 9.4), inner door at y 4.2-5.5
  - [9.4, 3.0, 9.4, 4.2]
  - [9.4, 5.5, 9.4, 9.0]
boxes:
  - [1.3, 5.0, 3.3, 6.2]     # L1: table
  - [0.0, 8.2, 1.6, 9.0]     # L1: cabinet against the wall
  - [6.2, 5.4, 8.1, 6.5]     # L2: bench
  - [10.9, 7.0, 12.6, 8.0]   # L3: desk
  - [13.3, 3.0, 14.0, 4.6]   # L3: shelf against the wall
  - [5.6, 0.0, 7.8, 0.6]     # corridor: counter against the wall
circles:
  - [3.4, 8.0, 0.3]          # L1: bin
  - [8.0, 7.9, 0.35]         # L2: pillar
  - [11.6, 4.6, 0.35]        # L3: pillar
  - [4.6, 1.6, 0.3]          # corridor: pillar
  - [10.4, 1.3, 0.3]         # corridor: pillar
polygons:
  - [[4.6, 4.0], [5.4, 3.9], [5.5, 4.8], [4.6, 4.9]]   # L2: armchair against the wall
starts:
  corridor: {x: 1.5, y: 1.5, theta_deg: 0}
  l1: {x: 2.3, y: 4.1, theta_deg: 90}
  l2: {x: 7.0, y: 7.3, theta_deg: 0}
  l3: {x: 11.7, y: 6.0, theta_deg: 180}
goals:
  l1_corner: [0.8, 7.0]
  l3_corner: [13.2, 8.2]
