"""The demo's stage 3 (`fuzzy-avoid demo`): the trained rule base in an unseen course.

    ros2 launch fuzzy_avoid demo_navigate.launch.py rule_base:=demo_out/trained_rulebase.json
    ros2 topic pub --once /goal_pose geometry_msgs/msg/PoseStamped \\
        "{header: {frame_id: map}, pose: {position: {x: 9.4, y: 3.5}}}"

sim_node in lockstep in 'course_9' (start (1.0, 3.5), goal (9.4, 3.5)) and the avoidance
node with the rule base of stage 2 (demo_train.launch.py); it reports arrival on
goal_reached.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("rule_base", default_value="demo_out/trained_rulebase.json",
                              description="the rule base of stage 2"),
        DeclareLaunchArgument("world", default_value="course_9",
                              description="an obstacle course the training never saw"),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution(
                [FindPackageShare("fuzzy_avoid"), "launch", "sim_avoidance.launch.py"])),
            launch_arguments={
                "rule_base": LaunchConfiguration("rule_base"),
                "world": LaunchConfiguration("world"),
                "lockstep": "true",
                "use_sim_time": "true",  # lockstep's clock: stamps and timeouts agree
            }.items(),
        ),
    ])
