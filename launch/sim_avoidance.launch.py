"""sim_node and the avoidance node: a learned rule base drives the simulated robot.

    ros2 launch fuzzy_avoid sim_avoidance.launch.py world:=course_9 rule_base:=default
    ros2 launch fuzzy_avoid sim_avoidance.launch.py world:=course_9 goal:=9.4,3.5

Without a goal the robot wanders, avoiding obstacles; give it one on goal_pose (RViz "2D
Goal Pose", fixed frame map) to navigate.  `goal:=X,Y` (in map) sends the goal before the
robot's first step -- sim_node starts once the avoidance node has it -- and ends the launch
when the robot reaches it (this sends and watches with `ros2 topic`).  `namespace:=robot1`
puts both nodes under /robot1 and their frames under robot1/ (`frame_prefix`), so several
robots share one /tf.  `lockstep:=true` steps the simulator once per command, every node on
sim time (`use_sim_time` follows `lockstep`).  When either node exits the launch ends (exit
code 1 if it failed).  Every other parameter is at its default from
share/fuzzy_avoid/config/*.yaml (copy a file and add it to `parameters` to change more).
"""

import shutil

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    ExecuteProcess,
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
    """A launch argument as a parameter value of type ``kind``."""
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
    return prefix


def goal_of(context):
    """The goal argument: None, or (x, y) in map."""
    text = LaunchConfiguration("goal").perform(context).strip()
    if text == "none":
        return None
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"launch argument 'goal' must be X,Y in metres (or none), got "
                         f"{text!r}") from None
    return x, y


def topic(context, name):
    """The absolute name of the topic ``name`` in the nodes' namespace."""
    namespace = LaunchConfiguration("namespace").perform(context).strip("/")
    return f"/{namespace}/{name}" if namespace else f"/{name}"


def launch_setup(context):
    """The two nodes; with a goal, sim_node starts once the goal has been sent."""
    sim_node = Node(
        package="fuzzy_avoid", executable="sim_node", name="sim_node",
        namespace=LaunchConfiguration("namespace"), output="screen", on_exit=end_launch,
        parameters=[config("sim_node"), {
            "world": value("world", str),
            "lockstep": value("lockstep", bool),
            "use_sim_time": value("use_sim_time", bool),
            "frame_prefix": value("frame_prefix", str),
        }],
    )
    avoidance = Node(
        package="fuzzy_avoid", executable="avoidance", name="avoidance",
        namespace=LaunchConfiguration("namespace"), output="screen", on_exit=end_launch,
        parameters=[config("avoidance"), {
            "rule_base": value("rule_base", str),
            "use_sim_time": value("use_sim_time", bool),
            "frame_id": frame("base_link"),
        }],
    )
    frames = SetLaunchConfiguration("frame_prefix", resolve(context))
    goal = goal_of(context)
    if goal is None:
        return [frames, sim_node, avoidance]
    if shutil.which("ros2") is None:
        raise ValueError("goal:=X,Y sends the goal with `ros2 topic`, which is not on PATH "
                         "(source a ROS 2 install, or give goal:=none and send it yourself)")
    pose = f"{{header: {{frame_id: map}}, pose: {{position: {{x: {goal[0]}, y: {goal[1]}}}}}}}"
    arrival = ExecuteProcess(
        name="goal_reached",
        cmd=["ros2", "topic", "echo", "--once", "--no-daemon", topic(context, "goal_reached"),
             "geometry_msgs/msg/PoseStamped"],
        output="log", on_exit=end_launch)

    def start_the_robot(event, context):
        if event.returncode != 0:
            return end_launch(event, context)
        return [arrival, sim_node]

    send = ExecuteProcess(
        name="send_goal",
        # --once waits until the avoidance node subscribes, then publishes and exits
        cmd=["ros2", "topic", "pub", "--once", topic(context, "goal_pose"),
             "geometry_msgs/msg/PoseStamped", pose],
        output="log", on_exit=start_the_robot)
    return [frames, avoidance, send]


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
        DeclareLaunchArgument("world", default_value="rooms",
                              description="shipped world name or world .yaml file"),
        DeclareLaunchArgument("rule_base", default_value="default",
                              description="rule-base JSON file, 'default' or 'paper-initial'"),
        DeclareLaunchArgument("lockstep", default_value="false",
                              description="true: the simulator steps once per cmd_vel"),
        DeclareLaunchArgument("use_sim_time", default_value=LaunchConfiguration("lockstep"),
                              description="true: every node on sim_node's /clock (default: "
                                          "as lockstep, which needs it)"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of both nodes (e.g. robot1)"),
        DeclareLaunchArgument("frame_prefix", default_value="auto",
                              description="before every frame id but map (auto: NAMESPACE/, "
                                          "nothing without a namespace; none: no prefix)"),
        DeclareLaunchArgument("goal", default_value="none",
                              description="X,Y in map: sent before the robot moves; the "
                                          "launch ends on arrival (none: no goal)"),
        OpaqueFunction(function=launch_setup),
    ])
