"""sim_node and the avoidance node: a learned rule base drives the simulated robot.

    ros2 launch fuzzy_avoid sim_avoidance.launch.py world:=course_9 rule_base:=default

Give it a goal on goal_pose (RViz "2D Goal Pose", fixed frame map) to navigate; without
one it wanders, avoiding obstacles.  Every other parameter is at its default from
share/fuzzy_avoid/config/*.yaml (copy a file and add it to `parameters` to change more).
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
        DeclareLaunchArgument("world", default_value="rooms",
                              description="shipped world name or world .yaml file"),
        DeclareLaunchArgument("rule_base", default_value="default",
                              description="rule-base JSON file, 'default' or 'paper-initial'"),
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
            package="fuzzy_avoid", executable="avoidance", name="avoidance",
            namespace=LaunchConfiguration("namespace"), output="screen",
            parameters=[config("avoidance"), {
                "rule_base": value("rule_base", str),
                "use_sim_time": value("use_sim_time", bool),
            }],
        ),
    ])
