# teleop -- keyboard teleoperation (or a scripted demonstrator) that records demonstrations to MCAP bags
# Every parameter with its default. Generated from fuzzy_avoid/ros/specs.py by
# `python -m fuzzy_avoid.ros.config_files`: edit a copy, not this file. Use it with
#   ros2 run fuzzy_avoid teleop --ros-args --params-file FILE
# or as a launch file's parameters; `teleop --help` says the same.
/**/teleop:
  ros__parameters:
    # Linear speed of the motion keys (m/s); q/z and w/x scale it. Range [0.01, 0.5].
    speed: 0.15
    # Turn rate of the motion keys (rad/s); q/z and e/c scale it. Steering per step = turn
    # * time_step. Range [0.01, 1.7453].
    turn: 1.0
    # Publishing (and screen) rate while moving (Hz). The default gives one command per
    # 0.3 s decision step. Range [0.5, 50].
    rate: 3.333333
    # Hold the last motion key this long (s), then stop (terminals send no key-up events).
    # Range [0.05, 10].
    key_timeout: 0.6
    # Bag directory to record to ('' = no recording). Must not exist.
    record: ''
    # Topics to record (relative names resolve in the node's namespace).
    topics:
      - 'sonar/s01'
      - 'sonar/s02'
      - 'sonar/s03'
      - 'sonar/s04'
      - 'sonar/s05'
      - 'sonar/s06'
      - 'sonar/s07'
      - 'sonar/s08'
      - 'sonar/s09'
      - 'sonar/s10'
      - 'sonar/s11'
      - 'sonar/s12'
      - 'sonar/s13'
      - 'sonar/s14'
      - 'sonar/s15'
      - 'sonar/s16'
      - 'sonar/s17'
      - 'sonar/s18'
      - 'sonar/s19'
      - 'sonar/s20'
      - 'sonar/s21'
      - 'sonar/s22'
      - 'sonar/s23'
      - 'sonar/s24'
      - 'cmd_vel'
      - 'odom'
      - '/clock'
    # Who drives. One of: keyboard, demonstrator.
    source: 'keyboard'
    # Demonstrator only: world name or file whose map picks its episode starts (or travel
    # goals); '' = no map: f(d) alone, no teleports.
    world: 'rooms'
    # Demonstrator only: how it covers the world. episodes: steering is always f(d); every
    # episode_steps commands (or when it loops) it starts a new episode at a random free
    # pose, sent on initialpose. travel: one continuous drive, f(d) plus a gated turn
    # toward far goals on grid paths. none: f(d) only. One of: episodes, travel, none.
    wander: 'episodes'
    # Demonstrator, wander episodes: commands per episode. Range [1, 1e+07].
    episode_steps: 300
    # Demonstrator only: seed of its episode starts / travel goals. Range [0,
    # 2.14748e+09].
    seed: 0
    # Demonstrator only: stop after this many commands (0 = run until Ctrl-C). Range [0,
    # 1e+09].
    max_steps: 0
    # Decision period dT (s): the demonstrator publishes angular.z = steering per step /
    # time_step. Range [0.05, 2].
    time_step: 0.3
    # Demonstrator with record: wait up to this long (s) for every recorded topic to have
    # a publisher before the first command. Range [0, 600].
    wait_topics: 10.0
    # Compression of the bag's MCAP chunks. One of: zstd, lz4, none.
    compression: 'zstd'
    # Draw the top-down view when stdout is a terminal.
    screen: true
    # Publish cmd_vel as geometry_msgs/TwistStamped (as Jazzy's diff_drive_controller and
    # Nav2 expect) instead of Twist.
    stamped: false
    # frame_id of a stamped cmd_vel.
    frame_id: 'base_link'
