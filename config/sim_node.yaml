# sim_node -- 2-D simulator of the paper's 24-sonar robot (sonar/sNN, odom, bumper; cmd_vel in)
# Every parameter with its default. Generated from fuzzy_avoid/ros/specs.py by
# `python -m fuzzy_avoid.ros.config_files`: edit a copy, not this file. Use it with
#   ros2 run fuzzy_avoid sim_node --ros-args --params-file FILE
# or as a launch file's parameters; `sim_node --help` says the same.
/**/sim_node:
  ros__parameters:
    # Shipped world name or path to a world .yaml file.
    world: 'rooms'
    # Step dT (s) of eq. (19); angular.z * dT = steering. Range [0.05, 2].
    time_step: 0.3
    # true: step once per cmd_vel, sim-time stamps and /clock; false: real time.
    lockstep: false
    # Sonar noise n: Gaussian with sigma = n * distance (Table VII). Range [0, 1].
    noise: 0.0
    # Seed of the noise generators (-1: unseeded). Range >= -1.
    seed: -1
    # Start pose: a start name of the world, 'x,y,theta' (m, m, rad), or '' for the
    # world's first start.
    start: ''
    # What a collision does. One of: stop, backtrack, reset.
    collision_policy: 'stop'
    # Specular misses: a wall met at an incidence (sonar axis to wall normal) beyond this
    # angle (deg) gives no echo; the sonar reads the next obstacle in its cone or +inf.
    # Discs always echo. 90: off. Range [0, 90].
    artifacts.specular_angle: 90.0
    # Dropouts: probability that a reading is lost (+inf), per sonar and scan. Range [0,
    # 1].
    artifacts.dropout: 0.0
    # Crosstalk: probability that a sonar hears a neighbour's burst (k-1 or k+1) and reads
    # the earlier of its own and the neighbour's echo, per sonar and scan. Range [0, 1].
    artifacts.crosstalk: 0.0
    # Late delivery: the sonars of artifacts.delayed_sonars deliver the reading measured
    # this long before (s, in whole steps of time_step), with that measurement's stamp.
    # Range [0, 60].
    artifacts.delay: 0.0
    # Sonars delivered late, e.g. '5-11' (the front) or '3,7-9'; '' for all 24.
    artifacts.delayed_sonars: ''
    # Real time: stop the robot after this many seconds without cmd_vel. Range [0.05, 60].
    cmd_timeout: 1.0
    # Lockstep: re-publish the waiting scan (same stamp) every this many seconds. Range
    # [0.05, 60].
    lockstep_timeout: 1.0
    # Publish world_markers (<= 10 Hz).
    markers: true
    # cmd_vel is geometry_msgs/TwistStamped (as teleop_twist_keyboard with stamped:=true,
    # Nav2 with enable_stamped_cmd_vel) instead of Twist.
    stamped: false
    # Also publish the world as sensor_msgs/LaserScan on scan: a lidar at the robot centre
    # (frame base_link), one full turn per step, same stamp as the sonars.
    scan: false
    # Beams of the scan over the full turn, from -pi. Range [8, 20000].
    scan_beams: 360
    # range_min of the scan (m): nearer echoes read -inf. Range [0, 1].
    scan_range_min: 0.05
    # range_max of the scan (m): no echo within it reads +inf. Range [0.5, 100].
    scan_range_max: 8.0
    # Scan noise n: Gaussian with sigma = n * distance, as the sonars' noise (its own
    # generator). Range [0, 1].
    scan_noise: 0.0
    # Publish TF: odom -> base_link every step; static map -> odom (identity) and
    # base_link -> sonar_NN (the sonars on the rim). Needs tf2_msgs, which every ROS 2
    # install has.
    publish_tf: true
    # Put before every frame id published (TF, odom, sonars, bumper, scan) but the shared
    # 'map', as robot_state_publisher's frame_prefix: e.g. 'robot1/' gives map ->
    # robot1/odom -> robot1/base_link, so robots on one /tf do not collide. The launch
    # files default it to NAMESPACE/.
    frame_prefix: ''
