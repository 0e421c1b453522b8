# trainer -- supervised learning from bags or live demonstrations, then on-line reinforcement learning against sim_node or on a robot
# Every parameter with its default. Generated from fuzzy_avoid/ros/specs.py by
# `python -m fuzzy_avoid.ros.config_files`: edit a copy, not this file. Use it with
#   ros2 run fuzzy_avoid trainer --ros-args --params-file FILE
# or as a launch file's parameters; `trainer --help` says the same.
/**/trainer:
  ros__parameters:
    # Demonstration bags (rosbag2 directories or .mcap/.db3 files) for the supervised
    # phase. Empty: no supervised phase from bags.
    bags: []
    # Rule base the supervised phase starts from (or RL, without demonstrations): a file,
    # 'paper-initial' or 'default'.
    init: 'paper-initial'
    # bags: the supervised phase from 'bags' at start-up, then reinforcement learning;
    # live: after the bags (if any), learn from live demonstrations on cmd_vel until
    # ~/reinforce is called. One of: bags, live.
    demonstrations: 'bags'
    # sim: reinforcement learning against sim_node (lockstep or not, bumper,
    # backtracking); robot: on a robot in real time, every command through the guard, no
    # bumper needed (used when present), nothing moved back. One of: sim, robot.
    target: 'sim'
    # Neither learn nor drive (the robot is stopped once); false goes on. Also the service
    # ~/pause. Can be changed while the node runs.
    paused: false
    # Reinforcement-learning steps in total (a resumed run continues up to this); 0 = no
    # reinforcement learning. Range [0, 1e+09].
    rl_steps: 10000
    # Where to save the learned rule base (JSON).
    output: ''
    # Learner checkpoint (default: output with .ckpt.json).
    checkpoint: ''
    # Continue from the checkpoint if it exists.
    resume: true
    # Directory the live demonstrations are recorded under, one bag per live phase
    # (live_001, live_002, ...; '' = OUTPUT_demos beside output).
    record: ''
    # Compression of the bag's MCAP chunks. One of: zstd, lz4, none.
    compression: 'zstd'
    # Save checkpoint and rule base every N steps or live pairs (0: only at switches, the
    # end and on shutdown). Range [0, 1e+09].
    checkpoint_every: 1000
    # SPG threshold tau of eq. (18) (Table IV: 0.25). Range [0, 1].
    tau: 0.25
    # psi of eq. (18). Range [0, 10].
    psi: 1.0
    # Learner readings: the shared recipe's (additive centres, the SPG's draw in eq. 16,
    # the progress reward, zone entries as failures; docs/design.md, 'Making RL learn') or
    # the paper's as printed. One of: shared, paper.
    recipe: 'shared'
    # Eq. (16): the recipe's, or with the applied action (printed), the perturbation y' -
    # y, or the SPG's draw (noise). One of: recipe, printed, perturbation, noise.
    eligibility: 'recipe'
    # Stochastic perturbation generator on (false: original Sutton-Barto).
    spg: true
    # Seed of the learner's random generator. Range [0, 2.14748e+09].
    seed: 0
    # Decision period ΔT (s): angular.z = y2 / ΔT. Range [0.05, 2].
    time_step: 0.3
    # target sim: seconds without a complete scan after which the simulator counts as gone
    # (stop, save, exit 1). Range [0.5, 600].
    sim_timeout: 5.0
    # target sim: seconds an answered scan may be repeated before the same command is sent
    # again (lost command in lockstep). Range [0.05, 60].
    resend_after: 0.5
    # A sonar silent for longer than this (s), or whose stamp is older on the node clock,
    # is unusable (read as blocked); with none usable, or a node clock that jumped back or
    # a /clock that stopped this long, the robot is stopped until data is fresh. Range
    # [0.05, 10].
    sensor_timeout: 0.9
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
    # Log a progress line every N steps or live pairs. Range [1, 1e+09].
    log_every: 1000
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
    # Publish cmd_vel as geometry_msgs/TwistStamped (as Jazzy's diff_drive_controller and
    # Nav2 expect) instead of Twist.
    stamped: false
    # frame_id of a stamped cmd_vel.
    frame_id: 'base_link'
