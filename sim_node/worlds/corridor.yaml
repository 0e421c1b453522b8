# A closed-loop corridor 1 m wide around a 6 m x 3 m block, for the tau sweep of Table V
# (the paper trains "in a corridor-like environment ... (1 m)", §V-B).  Start `cw` drives
# clockwise, `ccw` counter-clockwise, both in the middle of the west leg.
# Units: metres; format: docs/worlds.md.
name: corridor
description: closed-loop corridor 1 m wide (Table V)
bounds: [0.0, 0.0, 8.0, 5.0]
boxes:
  - [1.0, 1.0, 7.0, 4.0]
starts:
  cw: {x: 0.5, y: 2.5, theta_deg: 90}
  ccw: {x: 0.5, y: 2.5, theta_deg: -90}
