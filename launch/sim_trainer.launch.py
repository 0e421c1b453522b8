"""sim_node and the trainer: supervised learning on bags, then reinforcement learning.

    ros2 launch fuzzy_avoid sim_trainer.launch.py output:=rl.json \\
        bags:="[bags/rooms_demo_a, bags/rooms_demo_b]" rl_steps:=10000

The simulator runs in lockstep with the paper's training policy (backtrack four steps
and reverse on a collision) in rl_arena; the trainer saves `output` and its checkpoint
as it goes and exits when rl_steps are done (a restart resumes from the checkpoint).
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
    """A launch argument as a parameter value of type ``kind`` (None: read as YAML)."""
    return ParameterValue(LaunchConfiguration(argument), value_type=kind)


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
        DeclareLaunchArgument("use_sim_time", default_value="true",
                              description="true: every node on sim_node's /clock (keep it "
                                          "true with lockstep)"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of both nodes (e.g. robot1)"),
        Node(
            package="fuzzy_avoid", executable="sim_node", name="sim_node",
            namespace=LaunchConfiguration("namespace"), output="screen",
            parameters=[config("sim_node"), {
                "world": value("world", str),
                "collision_policy": value("collision_policy", str),
                "lockstep": value("lockstep", bool),
                "use_sim_time": value("use_sim_time", bool),
            }],
        ),
        Node(
            package="fuzzy_avoid", executable="trainer", name="trainer",
            namespace=LaunchConfiguration("namespace"), output="screen",
            parameters=[config("trainer"), {
                "output": value("output", str),
                "bags": value("bags"),
                "init": value("init", str),
                "rl_steps": value("rl_steps", int),
                "checkpoint_every": value("checkpoint_every", int),
                "resume": value("resume", bool),
                "use_sim_time": value("use_sim_time", bool),
            }],
        ),
    ])
