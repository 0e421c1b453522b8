"""The demo's stage 1 (`fuzzy-avoid demo`): the scripted demonstrator records a bag.

    ros2 launch fuzzy_avoid demo_record.launch.py bag:=demo_out/bags/demonstration

sim_node in lockstep in 'rooms', teleop's demonstrator driving 3000 commands and recording
them; teleop exits when done (stop the launch then).  Stage 2 is demo_train.launch.py.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("bag", default_value="demo_out/bags/demonstration",
                              description="bag directory to record to (new)"),
        DeclareLaunchArgument("steps", default_value="3000",
                              description="demonstration commands"),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution(
                [FindPackageShare("fuzzy_avoid"), "launch", "sim_teleop_record.launch.py"])),
            launch_arguments={
                "record": LaunchConfiguration("bag"),
                "world": "rooms",
                "source": "demonstrator",
                "max_steps": LaunchConfiguration("steps"),
                "prefix": "",
                "lockstep": "true",
                "use_sim_time": "true",  # lockstep's clock: stamps and timeouts agree
            }.items(),
        ),
    ])
