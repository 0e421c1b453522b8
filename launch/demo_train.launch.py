"""The demo's stage 2 (`fuzzy-avoid demo`): supervised learning on the bag, then RL.

    ros2 launch fuzzy_avoid demo_train.launch.py bag:=demo_out/bags/demonstration

sim_node in lockstep in 'rl_arena' with the backtrack policy; the trainer learns from the
bag of stage 1 (demo_record.launch.py), then takes 10000 reinforcement steps, saving
`output`, and exits.  Stage 3 is demo_navigate.launch.py.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("bag", default_value="demo_out/bags/demonstration",
                              description="the demonstration bag of stage 1"),
        DeclareLaunchArgument("output", default_value="demo_out/trained_rulebase.json",
                              description="where to save the learned rule base"),
        DeclareLaunchArgument("rl_steps", default_value="10000",
                              description="reinforcement-learning steps"),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution(
                [FindPackageShare("fuzzy_avoid"), "launch", "sim_trainer.launch.py"])),
            launch_arguments={
                "bags": ["[", LaunchConfiguration("bag"), "]"],
                "output": LaunchConfiguration("output"),
                "rl_steps": LaunchConfiguration("rl_steps"),
                "init": "paper-initial",
                "checkpoint_every": "2000",
                "resume": "false",
                "world": "rl_arena",
                "collision_policy": "backtrack",
                "lockstep": "true",
                "use_sim_time": "true",  # lockstep's clock: stamps and timeouts agree
            }.items(),
        ),
    ])
