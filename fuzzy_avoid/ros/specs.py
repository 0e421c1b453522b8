"""The four executables as their users see them: purpose, interfaces, parameters (ROS-free).

``--help``, start-up checks, the shipped ``config/*.yaml`` files and the launch files all
follow these specs, so a parameter is documented in exactly one place.
"""

from __future__ import annotations

from fuzzy_avoid.bag.writer import COMPRESSIONS
from fuzzy_avoid.core.constants import TIME_STEP, Y2_MAX
from fuzzy_avoid.core.interfaces import DEFAULT_RECORD_TOPICS
from fuzzy_avoid.core.safety import SafetyParams
from fuzzy_avoid.core.sonar_filter import FilterParams
from fuzzy_avoid.errors import InputError
from fuzzy_avoid.ros.params import NodeSpec, Param
from sim_node.artifacts import NO_ARTIFACTS, parse_sonars
from sim_node.sim import COLLISION_POLICIES
from teleop.keys import MAX_SPEED, MAX_TURN


def _world_given(value: str) -> str | None:
    return None if value.strip() else "must name a shipped world or a .yaml file"


def _frame_prefix_ok(value: str) -> str | None:
    if value.startswith("/"):
        return "must not start with '/' (tf2 frame ids have no leading slash): e.g. 'robot1/'"
    if any(c.isspace() for c in value):
        return "must not hold white space"
    return None


def _sonar_list(value: str) -> str | None:
    try:
        parse_sonars(value)
    except InputError as exc:
        return f"must name sonars like '5-11,19' or be '' for all: {exc}"
    return None


#: Sonar artifacts of real rings (sim_node.artifacts, with their sources); all off by default.
SONAR_ARTIFACT_PARAMS = (
    Param("artifacts.specular_angle", NO_ARTIFACTS.specular_angle,
          "Specular misses: a wall met at an incidence (sonar axis to wall normal) beyond this "
          "angle (deg) gives no echo; the sonar reads the next obstacle in its cone or +inf. "
          "Discs always echo. 90: off.", low=0.0, high=90.0),
    Param("artifacts.dropout", NO_ARTIFACTS.dropout,
          "Dropouts: probability that a reading is lost (+inf), per sonar and scan.",
          low=0.0, high=1.0),
    Param("artifacts.crosstalk", NO_ARTIFACTS.crosstalk,
          "Crosstalk: probability that a sonar hears a neighbour's burst (k-1 or k+1) and reads "
          "the earlier of its own and the neighbour's echo, per sonar and scan.",
          low=0.0, high=1.0),
    Param("artifacts.delay", 0.0,
          "Late delivery: the sonars of artifacts.delayed_sonars deliver the reading measured "
          "this long before (s, in whole steps of time_step), with that measurement's stamp.",
          low=0.0, high=60.0),
    Param("artifacts.delayed_sonars", "",
          "Sonars delivered late, e.g. '5-11' (the front) or '3,7-9'; '' for all 24.",
          check=_sonar_list),
)

SIM_NODE = NodeSpec(
    executable="sim_node",
    node_name="sim_node",
    summary="2-D simulator of the paper's 24-sonar robot (sonar/sNN, odom, bumper; cmd_vel in)",
    description="""
        Simulates the robot of Ye, Yung & Wang (2003): a disc of radius 0.20 m with a ring
        of 24 sonars (15 deg cones, 0.10-2.10 m, exact geometry, REP 117), kinematics
        eq. (19), collisions with a policy (stop, backtrack four steps and reverse as in the
        paper's training, or reset to the start). Real time: steps every time_step on the
        wall clock with the latest cmd_vel (zero after cmd_timeout). Lockstep: publishes a
        scan, waits for the next cmd_vel, steps, publishes /clock and the next scan (faster
        than real time for training); the waiting scan is re-published every
        lockstep_timeout. Time: in lockstep, or with use_sim_time:=true in either mode,
        stamps are sim time (dT per step) and sim_node publishes /clock (an absolute name:
        a namespace does not move it); otherwise stamps are wall time and no /clock goes
        out. Optionally the same world as a LaserScan (a lidar at the robot centre, frame
        base_link) and TF (map -> odom -> base_link -> sonar_NN) where tf2_msgs is
        installed. Worlds: `fuzzy-avoid world list`, format in docs/worlds.md.
    """,
    params=(
        Param("world", "rooms", "Shipped world name or path to a world .yaml file.",
              check=_world_given),
        Param("time_step", TIME_STEP, "Step dT (s) of eq. (19); angular.z * dT = steering.",
              low=0.05, high=2.0),
        Param("lockstep", False,
              "true: step once per cmd_vel, sim-time stamps and /clock; false: real time."),
        Param("noise", 0.0, "Sonar noise n: Gaussian with sigma = n * distance (Table VII).",
              low=0.0, high=1.0),
        Param("seed", -1, "Seed of the noise generators (-1: unseeded).", low=-1),
        Param("start", "",
              "Start pose: a start name of the world, 'x,y,theta' (m, m, rad), or '' for "
              "the world's first start."),
        Param("collision_policy", "stop", "What a collision does.", choices=COLLISION_POLICIES),
        *SONAR_ARTIFACT_PARAMS,
        Param("cmd_timeout", 1.0,
              "Real time: stop the robot after this many seconds without cmd_vel.",
              low=0.05, high=60.0),
        Param("lockstep_timeout", 1.0,
              "Lockstep: re-publish the waiting scan (same stamp) every this many seconds.",
              low=0.05, high=60.0),
        Param("markers", True, "Publish world_markers (<= 10 Hz)."),
        Param("stamped", False,
              "cmd_vel is geometry_msgs/TwistStamped (as teleop_twist_keyboard with "
              "stamped:=true, Nav2 with enable_stamped_cmd_vel) instead of Twist."),
        Param("scan", False,
              "Also publish the world as sensor_msgs/LaserScan on scan: a lidar at the robot "
              "centre (frame base_link), one full turn per step, same stamp as the sonars."),
        Param("scan_beams", 360, "Beams of the scan over the full turn, from -pi.",
              low=8, high=20000),
        Param("scan_range_min", 0.05, "range_min of the scan (m): nearer echoes read -inf.",
              low=0.0, high=1.0),
        Param("scan_range_max", 8.0, "range_max of the scan (m): no echo within it reads "
              "+inf.", low=0.5, high=100.0),
        Param("scan_noise", 0.0, "Scan noise n: Gaussian with sigma = n * distance, as the "
              "sonars' noise (its own generator).", low=0.0, high=1.0),
        Param("publish_tf", True,
              "Publish TF: odom -> base_link every step; static map -> odom (identity) and "
              "base_link -> sonar_NN (the sonars on the rim). Needs tf2_msgs, which every "
              "ROS 2 install has."),
        Param("frame_prefix", "",
              "Put before every frame id published (TF, odom, sonars, bumper, scan) but the "
              "shared 'map', as robot_state_publisher's frame_prefix: e.g. 'robot1/' gives "
              "map -> robot1/odom -> robot1/base_link, so robots on one /tf do not collide. "
              "The launch files default it to NAMESPACE/.", check=_frame_prefix_ok),
    ),
    interfaces=(
        "pub  sonar/s01 .. sonar/s24  sensor_msgs/msg/Range (reliable, depth 24)",
        "pub  odom                    nav_msgs/msg/Odometry (frame odom, child base_link)",
        "pub  bumper                  sensor_msgs/msg/Range (-inf: the step collided)",
        "pub  scan                    sensor_msgs/msg/LaserScan (scan:=true; frame base_link)",
        "pub  /clock                  rosgraph_msgs/msg/Clock (lockstep or use_sim_time)",
        "pub  /tf /tf_static          tf2_msgs/msg/TFMessage (publish_tf, where installed)",
        "pub  world_markers           visualization_msgs/msg/MarkerArray (frame map)",
        "sub  cmd_vel                 geometry_msgs/msg/Twist (TwistStamped: stamped:=true)",
        "sub  initialpose             geometry_msgs/msg/PoseWithCovarianceStamped",
        "srv  ~/reset                 std_srvs/srv/Trigger (robot back to its start)",
    ),
)


def _topic_list(value: list[str]) -> str | None:
    if not value:
        return "must name at least one topic"
    bad = [t for t in value if not t.strip() or " " in t]
    return f"has invalid topic names {bad}" if bad else None


#: The parameters of every node that publishes cmd_vel (Jazzy's teleop_twist_keyboard names).
CMD_VEL_PARAMS = (
    Param("stamped", False, "Publish cmd_vel as geometry_msgs/TwistStamped (as Jazzy's "
          "diff_drive_controller and Nav2 expect) instead of Twist."),
    Param("frame_id", "base_link", "frame_id of a stamped cmd_vel."),
)

#: Where a node that reads the sonars gets them (fuzzy_avoid/ros/readings.py).
INPUT_PARAMS = (
    Param("input", "sonar", "Where the 24 sonar readings come from: sonar = 24 "
          "sensor_msgs/Range topics PREFIX/s01 .. s24; scan = one sensor_msgs/LaserScan on "
          "'scan' (remap it to the lidar), binned into the 24 sonar cones.",
          choices=("sonar", "scan")),
    Param("sonar_prefix", "sonar", "input sonar: the topics are PREFIX/s01 .. PREFIX/s24."),
    Param("scan_x", 0.0, "input scan: x of the scan's frame in base_link (m).",
          low=-5.0, high=5.0),
    Param("scan_y", 0.0, "input scan: y of the scan's frame in base_link (m).",
          low=-5.0, high=5.0),
    Param("scan_yaw", 0.0, "input scan: yaw of the scan's frame in base_link (rad).",
          low=-3.1416, high=3.1416),
)

TELEOP = NodeSpec(
    executable="teleop",
    node_name="teleop",
    summary="keyboard teleoperation (or a scripted demonstrator) that records demonstrations "
            "to MCAP bags",
    description="""
        Drive the robot from the terminal with teleop_twist_keyboard's keys (u i o / j k l /
        m , . to move, k or space to stop, q/z w/x e/c to scale speed and turn) while a
        top-down view shows the robot, its 24 sonars and the world around (from
        world_markers and odom; sonars alone on a real robot). With record:=DIR every
        topic in 'topics' goes, as received, into a rosbag2 directory with MCAP storage
        (metadata.yaml v9) that a SIGKILL damages by at most the last second: 'fuzzy-avoid
        bag recover DIR' indexes an unclosed bag. With source:=demonstrator a scripted
        careful operator drives instead (0.15 m/s, one command per scan: works with
        sim_node in lockstep), planning travel on the 'world' file and following it with
        odom; obstacle avoidance uses the sonars only. Ctrl-C stops the robot, closes the
        bag and restores the terminal.
    """,
    params=(
        Param("speed", 0.15, "Linear speed of the motion keys (m/s); q/z and w/x scale it.",
              low=0.01, high=MAX_SPEED),
        Param("turn", 1.0, "Turn rate of the motion keys (rad/s); q/z and e/c scale it. "
              "Steering per step = turn * time_step.", low=0.01, high=round(MAX_TURN, 4)),
        Param("rate", round(1.0 / TIME_STEP, 6),
              "Publishing (and screen) rate while moving (Hz). The default gives one "
              "command per 0.3 s decision step.", low=0.5, high=50.0),
        Param("key_timeout", 0.6, "Hold the last motion key this long (s), then stop "
              "(terminals send no key-up events).", low=0.05, high=10.0),
        Param("record", "", "Bag directory to record to ('' = no recording). Must not "
              "exist."),
        Param("topics", list(DEFAULT_RECORD_TOPICS),
              "Topics to record (relative names resolve in the node's namespace).",
              check=_topic_list),
        Param("source", "keyboard", "Who drives.", choices=("keyboard", "demonstrator")),
        Param("world", "rooms", "Demonstrator only: world name or file whose map picks its "
              "episode starts (or travel goals); '' = no map: f(d) alone, no teleports."),
        Param("wander", "episodes", "Demonstrator only: how it covers the world. episodes: "
              "steering is always f(d); every episode_steps commands (or when it loops) it "
              "starts a new episode at a random free pose, sent on initialpose. travel: one "
              "continuous drive, f(d) plus a gated turn toward far goals on grid paths. "
              "none: f(d) only.", choices=("episodes", "travel", "none")),
        Param("episode_steps", 300, "Demonstrator, wander episodes: commands per episode.",
              low=1, high=10**7),
        Param("seed", 0, "Demonstrator only: seed of its episode starts / travel goals.",
              low=0, high=2**31 - 1),
        Param("max_steps", 0, "Demonstrator only: stop after this many commands (0 = run "
              "until Ctrl-C).", low=0, high=10**9),
        Param("time_step", TIME_STEP, "Decision period dT (s): the demonstrator publishes "
              "angular.z = steering per step / time_step.", low=0.05, high=2.0),
        Param("wait_topics", 10.0, "Demonstrator with record: wait up to this long (s) for "
              "every recorded topic to have a publisher before the first command.",
              low=0.0, high=600.0),
        Param("compression", "zstd", "Compression of the bag's MCAP chunks.",
              choices=COMPRESSIONS),
        Param("screen", True, "Draw the top-down view when stdout is a terminal."),
        *CMD_VEL_PARAMS,
    ),
    interfaces=(
        "pub  cmd_vel                 geometry_msgs/msg/Twist (linear.x m/s, angular.z rad/s; "
        "TwistStamped: stamped)",
        "sub  sonar/s01 .. sonar/s24  sensor_msgs/msg/Range (screen, demonstrator)",
        "sub  odom                    nav_msgs/msg/Odometry (screen, demonstrator)",
        "sub  world_markers           visualization_msgs/msg/MarkerArray (screen)",
        "sub  bumper                  sensor_msgs/msg/Range (demonstrator: counts collisions)",
        "sub  <topics>                anything, raw, when recording",
    ),
)


_SAFE = SafetyParams()
_FILTER = FilterParams()

#: The guard's parameters (fuzzy_avoid.core.safety.SafetyParams and FilterParams, all but
#: the shared time_step), read when safety is on.
SAFETY_PARAMS = (
    Param("safety.time_to_contact", _SAFE.time_to_contact,
          "The least time to contact (s) a forward or reverse move may have with an echo "
          "in the cones across its path (the filter's delay is added).", low=0.2, high=10.0),
    Param("safety.stop_distance", _SAFE.stop_distance,
          "Contact distance (m) a move never uses up.", low=0.0, high=0.5),
    Param("safety.lateral_margin", _SAFE.lateral_margin,
          "Added to the robot radius for the swept path (m).", low=0.0, high=0.3),
    Param("safety.creep_speed", _SAFE.creep_speed,
          "Below this allowed speed (m/s) the front counts as blocked: turn in place.",
          low=0.0, high=0.2),
    Param("safety.turn_step", _SAFE.turn_step,
          "Turn in place per step (rad) while the front is blocked; at most "
          "safety.max_steer.", low=0.01, high=Y2_MAX),
    Param("safety.release_distance", _SAFE.release_distance,
          "Free path straight ahead (m, beyond stop_distance) that ends a turn in place.",
          low=0.0, high=2.0),
    Param("safety.commit_steps", _SAFE.commit_steps,
          "Steps after a turn in place without steering back toward the escaped side.",
          low=0, high=100),
    Param("safety.side_memory_steps", _SAFE.side_memory_steps,
          "A new block within this many steps of a release turns the same way again.",
          low=0, high=1000),
    Param("safety.memory_steps", _SAFE.memory_steps,
          "Scans the near-field memory keeps echoes for (0: no memory).", low=0, high=50),
    Param("safety.memory_range", _SAFE.memory_range,
          "Echoes within this range (m) of their sonar are remembered.", low=0.0, high=2.1),
    Param("safety.blocked_scans", _SAFE.blocked_scans,
          "A sonar blocked or unusable in this many of the last safety.blocked_window raw "
          "scans counts as blocked whatever the filter says; a front the near view keeps "
          "blocked this many steps turns the robot in place (0: never).", low=0, high=50),
    Param("safety.blocked_window", _SAFE.blocked_window,
          "Raw scans rule 5 counts blocked or unusable readings over (at least "
          "safety.blocked_scans).", low=1, high=50),
    Param("safety.max_steer", _SAFE.max_steer,
          "Turn limit of the guarded command (rad per step).", low=0.01, high=Y2_MAX),
    Param("safety.filter_window", _FILTER.window,
          "Scans per sonar in the median filter (1 = no filtering; the filter delays an "
          "approaching echo by (window - 1) / 2 scans, counted in the limit).",
          low=1, high=25),
    Param("safety.filter_compensate_motion", _FILTER.compensate_motion,
          "Carry the filter's past echoes with the robot's motion between scans."),
    Param("safety.filter_smooth", _FILTER.smooth,
          "Give the rule base and the navigator the filter's smoothed view (the mean of the "
          "middle votes) instead of the median."),
    Param("safety.filter_clear_scans", _FILTER.clear_scans,
          "Danger needs no confirmation, free space does: a near echo limits the speed from "
          "the scan it is read in, and a place stays near until it has read clear this "
          "many scans in a row (at most safety.filter_window); after a start or reset the "
          "robot waits this many scans before it moves.", low=1, high=25),
)


def _rule_base_given(value: str) -> str | None:
    return None if value.strip() else "must name a rule-base file or 'default'/'paper-initial'"


AVOIDANCE = NodeSpec(
    executable="avoidance",
    node_name="avoidance",
    summary="drop-in fuzzy obstacle avoidance: 24 sonars in, cmd_vel out",
    description="""
        Serves a learned rule base (Ye, Yung & Wang 2003) as a reactive controller: one
        cmd_vel per complete scan of the 24 sonars (REP 117; a group with no usable reading
        counts as very near). With a goal on goal_pose and odometry on odom it navigates:
        goal seeking fused with obstacle avoidance (fuzzy_avoid.core.navigator), stopping within
        goal_tolerance and reporting arrival on goal_reached. The guard (safety: a sonar filter
        and a safety layer, parameters safety.*) keeps every command's time to contact with
        what the sonars see above safety.time_to_contact and turns in place when the front
        is blocked; each decision's rule (pass, time_to_contact, turn_in_place, ...) goes
        out on ~/guard when it changes. Every sonar is judged on its own: stamped older
        than sensor_timeout or ahead of the node clock, or fed by two publishers, it is
        unusable and read as blocked. A watchdog publishes a zero command while any
        sonar's stamp has not advanced for sensor_timeout (on the node clock: sim time
        under use_sim_time), while no sonar is usable, and when the node clock jumps back
        or /clock stops; the sonar filter's history is then forgotten. Setting rule_base,
        or the ~/reload service, loads the file; a bad file is refused and the running rule
        base kept.
    """,
    params=(
        Param("rule_base", "default",
              "Rule-base JSON file, or 'default' (shipped, trained) or 'paper-initial'.",
              check=_rule_base_given, read_only=False),
        Param("time_step", TIME_STEP,
              "Decision period dT (s): angular.z = steering per step / time_step.",
              low=0.05, high=2.0),
        Param("sensor_timeout", round(3 * TIME_STEP, 6),
              "A sonar silent for longer than this (s), or whose stamp is older on the node "
              "clock, is unusable (read as blocked); with none usable, or a node clock that "
              "jumped back or a /clock that stopped this long, the robot is stopped until "
              "data is fresh.", low=0.05, high=10.0),
        Param("future_tolerance", 0.5,
              "A sonar stamped further ahead of the node clock than this (s; never less than "
              "time_step: a lockstep simulator's scan may come before its /clock) is "
              "unusable.", low=0.0, high=10.0),
        Param("goal_tolerance", 0.2,
              "Arrival radius (m) around a goal_pose goal.", low=0.01, high=10.0),
        Param("safety", True,
              "Sonar filter + safety layer (fuzzy_avoid.core.safety): never drive toward an "
              "echo closer than safety.time_to_contact; a blocked front turns the robot in "
              "place. false = the paper's method as published (raw readings, no limit)."),
        *SAFETY_PARAMS,
        Param("max_angular", Y2_MAX / TIME_STEP,
              "Turn limit (rad/s): |angular.z| never exceeds it (30 deg per 0.3 s step).",
              low=0.1, high=10.0),
        *CMD_VEL_PARAMS,
        *INPUT_PARAMS,
    ),
    interfaces=(
        "sub  sonar/s01 .. sonar/s24  sensor_msgs/msg/Range (sensor-data QoS; input sonar)",
        "sub  scan                    sensor_msgs/msg/LaserScan (sensor-data QoS; input scan)",
        "sub  odom                    nav_msgs/msg/Odometry (for navigation)",
        "sub  goal_pose               geometry_msgs/msg/PoseStamped (frame odom or map)",
        "pub  cmd_vel                 geometry_msgs/msg/Twist (or TwistStamped: stamped)",
        "pub  goal_reached            geometry_msgs/msg/PoseStamped (the goal, on arrival)",
        "pub  ~/guard                 diagnostic_msgs/msg/DiagnosticStatus (each change of the "
        "guard's rule; latched)",
        "pub  /diagnostics            diagnostic_msgs/msg/DiagnosticArray (1 Hz)",
        "srv  ~/reload                std_srvs/srv/Trigger (re-read rule_base)",
    ),
)


def _output_given(value: str) -> str | None:
    return None if value.strip() else "must be given (a path for the learned rule base)"


TRAINER = NodeSpec(
    executable="trainer",
    node_name="trainer",
    summary="supervised learning from bags or live demonstrations, then on-line reinforcement "
            "learning against sim_node or on a robot",
    description="""
        First the supervised phase: the pairs of the bags are read (a bad bag fails before
        anything is trained) and the rule base is trained by the on-line GDRFPA scheme
        from 'init'; the result is saved to 'output' at once. With demonstrations:=live the
        trainer then learns, supervised and on-line, from whatever drives the robot on
        cmd_vel (teleop, teleop_twist_keyboard, a joystick; Twist or TwistStamped): each
        command is paired with the scan it answered by the bags' rule, trained at once and
        recorded, with the sonars, into a bag under 'record' (replayable with train-sl);
        it publishes nothing meanwhile. Reinforcement learning (modified Sutton-Barto model
        with the SPG): every complete scan is one learning step and gets one cmd_vel.
        target:=sim (default) learns against a running sim_node: a scan is the 24 sonars
        and the bumper with one stamp, in lockstep each scan is answered once, a contact
        ends the trial (sim_node backtracks), and if the simulator goes silent for
        'sim_timeout' s the robot is stopped, everything saved, exit code 1. target:=robot
        learns on a robot in real time: every exploratory command goes through the guard
        (safety.*, as the avoidance node's), the guard's command is published, and a
        command the guard had to override ends the trial (r = -1) as an entry into eq.
        (9)'s zone does (and a contact, where a bumper publishes); the robot recovers by
        itself and the next trial begins where it stands; sonars older than
        sensor_timeout stop the robot and pause learning. Hand-over without a restart:
        the services ~/demonstrate and ~/reinforce switch between live demonstrations and
        reinforcement, ~/pause (or the parameter 'paused') pauses and resumes, ~/save saves.
        Checkpoint and rule base are saved every 'checkpoint_every' steps, at every switch,
        at the end and on SIGINT/SIGTERM; a restart resumes from the checkpoint.
        /diagnostics shows the phase, steps, failures and guard interventions per 1000
        steps and the rule coverage; one log line every 'log_every' steps.
        """,
    params=(
        Param("bags", [], "Demonstration bags (rosbag2 directories or .mcap/.db3 files) "
              "for the supervised phase. Empty: no supervised phase from bags."),
        Param("init", "paper-initial", "Rule base the supervised phase starts from (or RL, "
              "without demonstrations): a file, 'paper-initial' or 'default'."),
        Param("demonstrations", "bags", "bags: the supervised phase from 'bags' at start-up, "
              "then reinforcement learning; live: after the bags (if any), learn from live "
              "demonstrations on cmd_vel until ~/reinforce is called.",
              choices=("bags", "live")),
        Param("target", "sim", "sim: reinforcement learning against sim_node (lockstep or "
              "not, bumper, backtracking); robot: on a robot in real time, every command "
              "through the guard, no bumper needed (used when present), nothing moved back.",
              choices=("sim", "robot")),
        Param("paused", False, "Neither learn nor drive (the robot is stopped once); false "
              "goes on. Also the service ~/pause.", read_only=False),
        Param("rl_steps", 10000, "Reinforcement-learning steps in total (a resumed run "
              "continues up to this); 0 = no reinforcement learning.", low=0, high=10**9),
        Param("output", "", "Where to save the learned rule base (JSON).", _output_given),
        Param("checkpoint", "", "Learner checkpoint (default: output with .ckpt.json)."),
        Param("resume", True, "Continue from the checkpoint if it exists."),
        Param("record", "", "Directory the live demonstrations are recorded under, one bag "
              "per live phase (live_001, live_002, ...; '' = OUTPUT_demos beside output)."),
        TELEOP.param("compression"),
        Param("checkpoint_every", 1000, "Save checkpoint and rule base every N steps or live "
              "pairs (0: only at switches, the end and on shutdown).", low=0, high=10**9),
        Param("tau", 0.25, "SPG threshold tau of eq. (18) (Table IV: 0.25).", low=0.0, high=1.0),
        Param("psi", 1.0, "psi of eq. (18).", low=0.0, high=10.0),
        Param("recipe", "shared", "Learner readings: the shared recipe's (additive centres, "
              "the SPG's draw in eq. 16, the progress reward, zone entries as failures; "
              "docs/design.md, 'Making RL learn') or the paper's as printed.",
              choices=("shared", "paper")),
        Param("eligibility", "recipe", "Eq. (16): the recipe's, or with the applied action "
              "(printed), the perturbation y' - y, or the SPG's draw (noise).",
              choices=("recipe", "printed", "perturbation", "noise")),
        Param("spg", True, "Stochastic perturbation generator on (false: original "
              "Sutton-Barto)."),
        Param("seed", 0, "Seed of the learner's random generator.", low=0, high=2**31 - 1),
        Param("time_step", TIME_STEP, "Decision period ΔT (s): angular.z = y2 / ΔT.",
              low=0.05, high=2.0),
        Param("sim_timeout", 5.0, "target sim: seconds without a complete scan after which "
              "the simulator counts as gone (stop, save, exit 1).", low=0.5, high=600.0),
        Param("resend_after", 0.5, "target sim: seconds an answered scan may be repeated "
              "before the same command is sent again (lost command in lockstep).",
              low=0.05, high=60.0),
        AVOIDANCE.param("sensor_timeout"),
        *SAFETY_PARAMS,
        Param("log_every", 1000, "Log a progress line every N steps or live pairs.", low=1,
              high=10**9),
        *INPUT_PARAMS,
        *CMD_VEL_PARAMS,
    ),
    interfaces=(
        "sub  sonar/s01 .. sonar/s24  sensor_msgs/msg/Range  (sensor-data QoS; input sonar)",
        "sub  scan                    sensor_msgs/msg/LaserScan (sensor-data QoS; input scan)",
        "sub  bumper                  sensor_msgs/msg/Range  (-inf: the step collided; "
        "target robot: optional)",
        "sub  cmd_vel                 geometry_msgs/msg/Twist or TwistStamped (live "
        "demonstrations)",
        "pub  cmd_vel                 geometry_msgs/msg/Twist (reinforcement; TwistStamped: "
        "stamped)",
        "pub  /diagnostics            diagnostic_msgs/msg/DiagnosticArray (1 Hz)",
        "srv  ~/demonstrate           std_srvs/srv/Trigger (switch to live demonstrations)",
        "srv  ~/reinforce             std_srvs/srv/Trigger (switch to reinforcement learning)",
        "srv  ~/pause                 std_srvs/srv/SetBool (true: pause, false: go on)",
        "srv  ~/save                  std_srvs/srv/Trigger (save checkpoint and rule base now)",
    ),
)


#: Every executable's spec, by executable name.
SPECS = {spec.executable: spec for spec in (SIM_NODE, TELEOP, TRAINER, AVOIDANCE)}

__all__ = ["AVOIDANCE", "SAFETY_PARAMS", "SIM_NODE", "SONAR_ARTIFACT_PARAMS", "SPECS", "TELEOP",
           "TRAINER"]
