# avoidance -- drop-in fuzzy obstacle avoidance: 24 sonars in, cmd_vel out
# Every parameter with its default. Generated from fuzzy_avoid/ros/specs.py by
# `python -m fuzzy_avoid.ros.config_files`: edit a copy, not this file. Use it with
#   ros2 run fuzzy_avoid avoidance --ros-args --params-file FILE
# or as a launch file's parameters; `avoidance --help` says the same.
/**/avoidance:
  ros__parameters:
    # Rule-base JSON file, or 'default' (shipped, trained) or 'paper-initial'. Can be
    # changed while the node runs.
    rule_base: 'default'
    # Decision period dT (s): angular.z = steering per step / time_step. Range [0.05, 2].
    time_step: 0.3
    # A sonar silent for longer than this (s), or whose stamp is older on the node clock,
    # is unusable (read as blocked); with none usable, or a node clock that jumped back or
    # a /clock that stopped this long, the robot is stopped until data is fresh. Range
    # [0.05, 10].
    sensor_timeout: 0.9
    # A sonar stamped further ahead of the node clock than this (s; never less than
    # time_step: a lockstep simulator's scan may come before its /clock) is unusable.
    # Range [0, 10].
    future_tolerance: 0.5
    # Arrival radius (m) around a goal_pose goal. Range [0.01, 10].
    goal_tolerance: 0.2
    # Sonar filter + safety layer (fuzzy_avoid.core.safety): never drive toward an echo
    # closer than safety.time_to_contact; a blocked front turns the robot in place. false
    # = the paper's method as published (raw readings, no limit).
    safety: true
    # The least time to contact (s) a forward or reverse move may have with an echo in the
    # cones across its path (the filter's delay is added). Range [0.2, 10].
    safety.time_to_contact: 1.0
    # Contact distance (m) a move never uses up. Range [0, 0.5].
    safety.stop_distance: 0.05
    # Added to the robot radius for the swept path (m). Range [0, 0.3].
    safety.lateral_margin: 0.02
    # Below this allowed speed (m/s) the front counts as blocked: turn in place. Range [0,
    # 0.2].
    safety.creep_speed: 0.02
    # Turn in place per step (rad) while the front is blocked; at most safety.max_steer.
    # Range [0.01, 0.523599].
    safety.turn_step: 0.5235987755982988
    # Free path straight ahead (m, beyond stop_distance) that ends a turn in place. Range
    # [0, 2].
    safety.release_distance: 0.3
    # Steps after a turn in place without steering back toward the escaped side. Range [0,
    # 100].
    safety.commit_steps: 4
    # A new block within this many steps of a release turns the same way again. Range [0,
    # 1000].
    safety.side_memory_steps: 20
    # Scans the near-field memory keeps echoes for (0: no memory). Range [0, 50].
    safety.memory_steps: 6
    # Echoes within this range (m) of their sonar are remembered. Range [0, 2.1].
    safety.memory_range: 0.6
    # A sonar blocked or unusable in this many of the last safety.blocked_window raw scans
    # counts as blocked whatever the filter says; a front the near view keeps blocked this
    # many steps turns the robot in place (0: never). Range [0, 50].
    safety.blocked_scans: 3
    # Raw scans rule 5 counts blocked or unusable readings over (at least
    # safety.blocked_scans). Range [1, 50].
    safety.blocked_window: 9
    # Turn limit of the guarded command (rad per step). Range [0.01, 0.523599].
    safety.max_steer: 0.5235987755982988
    # Scans per sonar in the median filter (1 = no filtering; the filter delays an
    # approaching echo by (window - 1) / 2 scans, counted in the limit). Range [1, 25].
    safety.filter_window: 9
    # Carry the filter's past echoes with the robot's motion between scans.
    safety.filter_compensate_motion: true
    # Give the rule base and the navigator the filter's smoothed view (the mean of the
    # middle votes) instead of the median.
    safety.filter_smooth: true
    # Danger needs no confirmation, free space does: a near echo limits the speed from the
    # scan it is read in, and a place stays near until it has read clear this many scans
    # in a row (at most safety.filter_window); after a start or reset the robot waits this
    # many scans before it moves. Range [1, 25].
    safety.filter_clear_scans: 3
    # Turn limit (rad/s): |angular.z| never exceeds it (30 deg per 0.3 s step). Range
    # [0.1, 10].
    max_angular: 1.7453292519943295
    # Publish cmd_vel as geometry_msgs/TwistStamped (as Jazzy's diff_drive_controller and
    # Nav2 expect) instead of Twist.
    stamped: false
    # frame_id of a stamped cmd_vel.
    frame_id: 'base_link'
    # Where the 24 sonar readings come from: sonar = 24 sensor_msgs/Range topics
    # PREFIX/s01 .. s24; scan = one sensor_msgs/LaserScan on 'scan' (remap it to the
    # lidar), binned into the 24 sonar cones. One of: sonar, scan.
    input: 'sonar'
    # input sonar: the topics are PREFIX/s01 .. PREFIX/s24.
    sonar_prefix: 'sonar'
    # input scan: x of the scan's frame in base_link (m). Range [-5, 5].
    scan_x: 0.0
    # input scan: y of the scan's frame in base_link (m). Range [-5, 5].
    scan_y: 0.0
    # input scan: yaw of the scan's frame in base_link (rad). Range [-3.1416, 3.1416].
    scan_yaw: 0.0
