"""sim_node and teleop: drive the simulated robot and record a demonstration bag.

    ros2 launch fuzzy_avoid sim_teleop_record.launch.py record:=my_demo
    ros2 launch fuzzy_avoid sim_teleop_record.launch.py record:=my_demo \\
        source:=demonstrator lockstep:=true max_steps:=3000

The keyboard needs a terminal of its own: teleop starts under `prefix`, which by default
(`auto`) is `xterm -e` with the keyboard (apt install xterm; or give another terminal,
e.g. `prefix:="gnome-terminal --"`) and nothing with the scripted demonstrator; `none`
starts teleop without a prefix.  A prefix whose program is not installed is refused before
anything starts.  `record` must name a directory that does not exist yet; Ctrl-C (or
max_steps) closes the bag, and when teleop or sim_node exits the launch ends (exit code 1 if
it failed).  `namespace`, `frame_prefix`, `lockstep` and `use_sim_time` are as in
sim_avoidance.launch.py.
"""

import shlex
import shutil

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

#: The terminal the keyboard gets with prefix:=auto (package.xml declares it).
TERMINAL = "xterm -e"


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
    """frame_prefix 'auto' -> NAMESPACE/ ('' without a namespace), 'none' -> ''; refuse
    lockstep on the wall clock; teleop's command prefix, whose program must exist."""
    if flag(context, "lockstep") and not flag(context, "use_sim_time"):
        raise ValueError("lockstep:=true needs use_sim_time:=true (the default): in lockstep "
                         "the stamps are sim time, so every node must be on sim time")
    prefix = LaunchConfiguration("frame_prefix").perform(context).strip()
    if prefix == "auto":
        namespace = LaunchConfiguration("namespace").perform(context).strip("/")
        prefix = f"{namespace}/" if namespace else ""
    elif prefix == "none":
        prefix = ""
    command = LaunchConfiguration("prefix").perform(context).strip()
    if command == "auto":
        keyboard = LaunchConfiguration("source").perform(context).strip() == "keyboard"
        command = TERMINAL if keyboard else ""
    elif command == "none":
        command = ""
    words = shlex.split(command)
    if words and shutil.which(words[0]) is None:
        raise ValueError(f"prefix '{command}': '{words[0]}' is not installed (the keyboard "
                         "needs a terminal of its own: apt install xterm, or give another, "
                         "e.g. prefix:=\"gnome-terminal --\"; source:=demonstrator needs "
                         "none)")
    return [SetLaunchConfiguration("frame_prefix", prefix),
            SetLaunchConfiguration("prefix", command)]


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
        DeclareLaunchArgument("record", description="bag directory to record to (new)"),
        DeclareLaunchArgument("world", default_value="rooms",
                              description="world of the simulator and the demonstrator"),
        DeclareLaunchArgument("source", default_value="keyboard",
                              description="keyboard or demonstrator"),
        DeclareLaunchArgument("max_steps", default_value="0",
                              description="demonstrator: stop after this many commands"),
        DeclareLaunchArgument("prefix", default_value="auto",
                              description="command prefix of teleop (auto: a terminal, "
                                          "'xterm -e', for the keyboard, none for the "
                                          "demonstrator; none: no prefix)"),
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
        OpaqueFunction(function=resolve),
        Node(
            package="fuzzy_avoid", executable="sim_node", name="sim_node",
            namespace=LaunchConfiguration("namespace"), output="screen", on_exit=end_launch,
            parameters=[config("sim_node"), {
                "world": value("world", str),
                "lockstep": value("lockstep", bool),
                "use_sim_time": value("use_sim_time", bool),
                "frame_prefix": value("frame_prefix", str),
            }],
        ),
        Node(
            package="fuzzy_avoid", executable="teleop", name="teleop",
            namespace=LaunchConfiguration("namespace"), output="screen", on_exit=end_launch,
            prefix=LaunchConfiguration("prefix"),
            parameters=[config("teleop"), {
                "record": value("record", str),
                "world": value("world", str),
                "source": value("source", str),
                "max_steps": value("max_steps", int),
                "use_sim_time": value("use_sim_time", bool),
                "frame_id": frame("base_link"),
            }],
        ),
    ])
