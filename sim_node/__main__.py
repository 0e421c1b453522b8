"""`python -m sim_node` = `ros2 run fuzzy_avoid sim_node`."""

from sim_node.node import main

raise SystemExit(main())
