"""The demo's stage 3 (`fuzzy-avoid demo`): the trained rule base in an unseen course.

    ros2 launch fuzzy_avoid demo_navigate.launch.py rule_base:=demo_out/trained_rulebase.json

sim_node in lockstep in 'course_9' (start (1.0, 3.5)), every node on sim time, and the
avoidance node with the rule base of stage 2 (demo_train.launch.py), sent the course's goal
(9.4, 3.5) before the robot's first step, as the demo does; the avoidance node reports
arrival on goal_reached and in its log, and the launch ends.  `lockstep:=false` runs the
same in real time.  This is sim_avoidance.launch.py with the demo's defaults: every argument
of that file can be given here too (another course needs its own `goal`).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    # The demo's values are defaults, not fixed: a value given on the command line wins.
    return LaunchDescription([
        DeclareLaunchArgument("rule_base", default_value="demo_out/trained_rulebase.json",
                              description="the rule base of stage 2"),
        DeclareLaunchArgument("world", default_value="course_9",
                              description="an obstacle course the training never saw"),
        DeclareLaunchArgument("goal", default_value="9.4,3.5",
                              description="X,Y in map: course_9's goal, sent before the robot "
                                          "moves; the launch ends on arrival"),
        DeclareLaunchArgument("lockstep", default_value="true",
                              description="true: the simulator steps once per cmd_vel"),
        IncludeLaunchDescription(PythonLaunchDescriptionSource(PathJoinSubstitution(
            [FindPackageShare("fuzzy_avoid"), "launch", "sim_avoidance.launch.py"]))),
    ])
