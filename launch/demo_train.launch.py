"""The demo's stage 2 (`fuzzy-avoid demo`): supervised learning on the bag, then RL.

    ros2 launch fuzzy_avoid demo_train.launch.py bags:="[demo_out/bags/demonstration]"

sim_node in lockstep in 'rl_arena' with the backtrack policy; the trainer learns from the
bag of stage 1 (demo_record.launch.py), then takes 10000 reinforcement steps from a fresh
start (`resume:=false`), saving `output`; when it is done the launch ends.  This is
sim_trainer.launch.py with the demo's defaults: every argument of that file can be given
here too.  Stage 3 is demo_navigate.launch.py.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    # The demo's values are defaults, not fixed: a value given on the command line wins.
    return LaunchDescription([
        DeclareLaunchArgument("bags", default_value="[demo_out/bags/demonstration]",
                              description="YAML list of demonstration bags (stage 1's)"),
        DeclareLaunchArgument("output", default_value="demo_out/trained_rulebase.json",
                              description="where to save the learned rule base"),
        DeclareLaunchArgument("checkpoint_every", default_value="2000",
                              description="save checkpoint and rule base every N steps"),
        DeclareLaunchArgument("resume", default_value="false",
                              description="continue from the checkpoint if it exists"),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution(
                [FindPackageShare("fuzzy_avoid"), "launch", "sim_trainer.launch.py"])),
            # (an include must be given the arguments the included file requires)
            launch_arguments={"output": LaunchConfiguration("output")}.items()),
    ])
