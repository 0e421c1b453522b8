"""`python -m sim_node` = `ros2 run fuzzy_avoid sim_node`."""

from sim_node.ros.node import main

raise SystemExit(main())
