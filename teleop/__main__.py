"""`python -m teleop` = `ros2 run fuzzy_avoid teleop`."""

from teleop.node import main

raise SystemExit(main())
