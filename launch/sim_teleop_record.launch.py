"""sim_node and teleop: drive the simulated robot and record a demonstration bag.

    ros2 launch fuzzy_avoid sim_teleop_record.launch.py record:=my_demo
    ros2 launch fuzzy_avoid sim_teleop_record.launch.py record:=my_demo \\
        source:=demonstrator prefix:="" lockstep:=true max_steps:=3000

The keyboard needs a terminal of its own: teleop starts under `prefix` (default
`xterm -e`); with the scripted demonstrator give `prefix:=""`.  `record` must name a
directory that does not exist yet; Ctrl-C (or max_steps) closes the bag.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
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


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("record", description="bag directory to record to (new)"),
        DeclareLaunchArgument("world", default_value="rooms",
                              description="world of the simulator and the demonstrator"),
        DeclareLaunchArgument("source", default_value="keyboard",
                              description="keyboard or demonstrator"),
        DeclareLaunchArgument("max_steps", default_value="0",
                              description="demonstrator: stop after this many commands"),
        DeclareLaunchArgument("prefix", default_value="xterm -e",
                              description="command prefix of teleop (a terminal for keys)"),
        DeclareLaunchArgument("lockstep", default_value="false",
                              description="true: the simulator steps once per cmd_vel"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="true: every node on sim_node's /clock"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of both nodes (e.g. robot1)"),
        Node(
            package="fuzzy_avoid", executable="sim_node", name="sim_node",
            namespace=LaunchConfiguration("namespace"), output="screen",
            parameters=[config("sim_node"), {
                "world": value("world", str),
                "lockstep": value("lockstep", bool),
                "use_sim_time": value("use_sim_time", bool),
            }],
        ),
        Node(
            package="fuzzy_avoid", executable="teleop", name="teleop",
            namespace=LaunchConfiguration("namespace"), output="screen",
            prefix=LaunchConfiguration("prefix"),
            parameters=[config("teleop"), {
                "record": value("record", str),
                "world": value("world", str),
                "source": value("source", str),
                "max_steps": value("max_steps", int),
                "use_sim_time": value("use_sim_time", bool),
            }],
        ),
    ])
