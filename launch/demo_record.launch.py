"""The demo's stage 1 (`fuzzy-avoid demo`): the scripted demonstrator records a bag.

    ros2 launch fuzzy_avoid demo_record.launch.py record:=demo_out/bags/demonstration

sim_node in lockstep in 'rooms', teleop's demonstrator driving 3000 commands (`max_steps`)
and recording them; when teleop is done the launch ends.  This is sim_teleop_record.launch.py
with the demo's defaults: every argument of that file can be given here too.  Stage 2 is
demo_train.launch.py.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    # The demo's values are defaults, not fixed: a value given on the command line wins.
    return LaunchDescription([
        DeclareLaunchArgument("record", default_value="demo_out/bags/demonstration",
                              description="bag directory to record to (new)"),
        DeclareLaunchArgument("max_steps", default_value="3000",
                              description="demonstration commands"),
        DeclareLaunchArgument("source", default_value="demonstrator",
                              description="keyboard or demonstrator"),
        DeclareLaunchArgument("world", default_value="rooms",
                              description="world of the simulator and the demonstrator"),
        DeclareLaunchArgument("lockstep", default_value="true",
                              description="true: the simulator steps once per cmd_vel"),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution(
                [FindPackageShare("fuzzy_avoid"), "launch", "sim_teleop_record.launch.py"])),
            # (an include must be given the arguments the included file requires)
            launch_arguments={"record": LaunchConfiguration("record")}.items()),
    ])
