"""`python -m teleop` = `ros2 run fuzzy_avoid teleop`."""

from teleop.ros.node import main

raise SystemExit(main())
