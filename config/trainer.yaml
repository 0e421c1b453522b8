# trainer -- supervised learning from bags, then on-line reinforcement learning against sim_node
# Every parameter with its default. Generated from fuzzy_avoid/ros/specs.py by
# `python -m fuzzy_avoid.ros.config_files`: edit a copy, not this file. Use it with
#   ros2 run fuzzy_avoid trainer --ros-args --params-file FILE
# or as a launch file's parameters; `trainer --help` says the same.
/**/trainer:
  ros__parameters:
    # Demonstration bags (rosbag2 directories or .mcap/.db3 files) for the supervised
    # phase. Empty: reinforcement learning starts from 'init'.
    bags: []
    # Rule base the supervised phase starts from (or RL, without bags): a file,
    # 'paper-initial' or 'default'.
    init: 'paper-initial'
    # Reinforcement-learning steps in total (a resumed run continues up to this); 0 =
    # supervised phase only. Range [0, 1e+09].
    rl_steps: 10000
    # Where to save the learned rule base (JSON).
    output: ''
    # Learner checkpoint (default: output with .ckpt.json).
    checkpoint: ''
    # Continue from the checkpoint if it exists.
    resume: true
    # Save checkpoint and rule base every N steps (0: only at the end and on shutdown).
    # Range [0, 1e+09].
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
    # Seconds without a complete scan after which the simulator counts as gone (stop,
    # save, exit 1). Range [0.5, 600].
    sim_timeout: 5.0
    # Seconds an answered scan may be repeated before the same command is sent again (lost
    # command in lockstep). Range [0.05, 60].
    resend_after: 0.5
    # Log a progress line every N steps. Range [1, 1e+09].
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
