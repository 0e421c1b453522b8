"""sim_node and the trainer: supervised learning on bags, then reinforcement learning.

    ros2 launch fuzzy_avoid sim_trainer.launch.py output:=rl.json \\
        bags:="[bags/rooms_demo_a, bags/rooms_demo_b]" rl_steps:=10000

The simulator runs in lockstep with the paper's training policy (backtrack four steps
and reverse on a collision) in rl_arena, every node on sim time; the trainer saves `output`
and its checkpoint as it goes, and when it is done (rl_steps) the launch ends (exit code 1
if a node failed).  A relaunch resumes from the checkpoint (`resume`).  `namespace`,
`frame_prefix`, `lockstep` and `use_sim_time` are as in sim_avoidance.launch.py.
"""

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    OpaqueFunction,
    SetLaunchConfiguration,
    Shutdown,
    TimerAction,
)
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def config(executable):
    """share/fuzzy_avoid/config/EXECUTABLE.yaml: every parameter at its default."""
    return PathJoinSubstitution([FindPackageShare("fuzzy_avoid"), "config",
                                 f"{executable}.yaml"])


def value(argument, kind=None):
    """A launch argument as a parameter value of type ``kind`` (None: read as YAML)."""
    return ParameterValue(LaunchConfiguration(argument), value_type=kind)


def frame(name):
    """The frame ``name`` under the robot's frame prefix."""
    return ParameterValue([LaunchConfiguration("frame_prefix"), name], value_type=str)


def flag(context, argument):
    """A true/false launch argument as a bool; anything else is an error that names it."""
    text = LaunchConfiguration(argument).perform(context).strip().lower()
    if text not in ("true", "false"):
        raise ValueError(f"launch argument '{argument}' must be true or false, got {text!r}")
    return text == "true"


def resolve(context):
    """frame_prefix 'auto' -> NAMESPACE/ ('' without a namespace), 'none' -> ''; and refuse
    lockstep on the wall clock (a lockstep simulator's stamps are sim time)."""
    if flag(context, "lockstep") and not flag(context, "use_sim_time"):
        raise ValueError("lockstep:=true needs use_sim_time:=true (the default): in lockstep "
                         "the stamps are sim time, so every node must be on sim time")
    prefix = LaunchConfiguration("frame_prefix").perform(context).strip()
    if prefix == "auto":
        namespace = LaunchConfiguration("namespace").perform(context).strip("/")
        prefix = f"{namespace}/" if namespace else ""
    elif prefix == "none":
        prefix = ""
    return [SetLaunchConfiguration("frame_prefix", prefix)]


def end_launch(event, context):
    """on_exit of a node the launch has no purpose without: end the launch; a failure (a
    non-zero exit) also makes `ros2 launch` exit 1 -- unless the launch is being stopped:
    Ctrl-C reaches every process of the group at once, and a node (xterm exits 2) may be
    seen to end before the launch has taken the signal, so the verdict waits a moment."""
    if context.is_shutdown:
        return None
    name, code = event.process_name, event.returncode
    if code == 0:
        return [Shutdown(reason=f"{name} finished")]

    def fail(context):
        if not context.is_shutdown:
            raise RuntimeError(f"{name} exited with code {code} (see its log above): ending "
                               "the launch")

    return [TimerAction(period=0.5, actions=[OpaqueFunction(function=fail)])]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("output", description="where to save the learned rule base"),
        DeclareLaunchArgument("bags", default_value="[]",
                              description="YAML list of demonstration bags ([]: RL only)"),
        DeclareLaunchArgument("init", default_value="paper-initial",
                              description="rule base to start from"),
        DeclareLaunchArgument("rl_steps", default_value="10000",
                              description="reinforcement-learning steps (0: supervised only)"),
        DeclareLaunchArgument("checkpoint_every", default_value="1000",
                              description="save checkpoint and rule base every N steps"),
        DeclareLaunchArgument("resume", default_value="true",
                              description="continue from the checkpoint if it exists"),
        DeclareLaunchArgument("world", default_value="rl_arena",
                              description="training world"),
        DeclareLaunchArgument("collision_policy", default_value="backtrack",
                              description="stop, backtrack or reset"),
        DeclareLaunchArgument("lockstep", default_value="true",
                              description="true: the simulator steps once per cmd_vel"),
        DeclareLaunchArgument("use_sim_time", default_value=LaunchConfiguration("lockstep"),
                              description="true: every node on sim_node's /clock (default: "
                                          "as lockstep, which needs it)"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of both nodes (e.g. robot1)"),
        DeclareLaunchArgument("frame_prefix", default_value="auto",
                              description="before every frame id but map (auto: NAMESPACE/, "
                                          "nothing without a namespace; none: no prefix)"),
        OpaqueFunction(function=resolve),
        Node(
            package="fuzzy_avoid", executable="sim_node", name="sim_node",
            namespace=LaunchConfiguration("namespace"), output="screen", on_exit=end_launch,
            parameters=[config("sim_node"), {
                "world": value("world", str),
                "collision_policy": value("collision_policy", str),
                "lockstep": value("lockstep", bool),
                "use_sim_time": value("use_sim_time", bool),
                "frame_prefix": value("frame_prefix", str),
            }],
        ),
        Node(
            package="fuzzy_avoid", executable="trainer", name="trainer",
            namespace=LaunchConfiguration("namespace"), output="screen", on_exit=end_launch,
            parameters=[config("trainer"), {
                "output": value("output", str),
                "bags": value("bags"),
                "init": value("init", str),
                "rl_steps": value("rl_steps", int),
                "checkpoint_every": value("checkpoint_every", int),
                "resume": value("resume", bool),
                "use_sim_time": value("use_sim_time", bool),
                "frame_id": frame("base_link"),
            }],
        ),
    ])
