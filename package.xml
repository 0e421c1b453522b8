<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fuzzy_avoid</name>
  <version>0.1.0</version>
  <description>
    Fuzzy obstacle avoidance for a 24-sonar ring robot, learned the way Ye, Yung and Wang
    (IEEE T-SMC-B 2003) describe: supervised learning from operator demonstrations (GDRFPA),
    then reinforcement learning (modified Sutton-Barto model with a stochastic perturbation
    generator). Ships a 2-D simulator, keyboard teleop with MCAP recording, the trainer and
    a drop-in avoidance node.
  </description>
  <maintainer email="maintainers@fuzzy-avoid.invalid">fuzzy_avoid maintainers</maintainer>
  <license>Apache-2.0</license>

  <!--
    Every runtime dependency, by its rosdep key.  Each one that setup.py's install_requires
    also names carries a "pip:" comment with that requirement's name, and a requirement
    without a rosdep key is listed as "pip only:" with what to do; test/package/
    test_package_metadata.py checks that every install_requires entry is accounted for.
  -->

  <!-- ROS 2 client library and interfaces -->
  <exec_depend>rclpy</exec_depend>  <!-- pip: ros-jazzy-rclpy -->
  <exec_depend>rcl_interfaces</exec_depend>  <!-- pip: ros-jazzy-rclpy -->
  <exec_depend>builtin_interfaces</exec_depend>  <!-- pip: ros-jazzy-rclpy -->
  <exec_depend>std_msgs</exec_depend>  <!-- pip: ros-jazzy-common-interfaces -->
  <exec_depend>std_srvs</exec_depend>  <!-- pip: ros-jazzy-common-interfaces -->
  <exec_depend>sensor_msgs</exec_depend>  <!-- pip: ros-jazzy-common-interfaces -->
  <exec_depend>geometry_msgs</exec_depend>  <!-- pip: ros-jazzy-common-interfaces -->
  <exec_depend>nav_msgs</exec_depend>  <!-- pip: ros-jazzy-common-interfaces -->
  <exec_depend>visualization_msgs</exec_depend>  <!-- pip: ros-jazzy-common-interfaces -->
  <exec_depend>rosgraph_msgs</exec_depend>  <!-- pip: ros-jazzy-rclpy -->
  <exec_depend>diagnostic_msgs</exec_depend>  <!-- pip: ros-jazzy-common-interfaces -->
  <exec_depend>ament_index_python</exec_depend>  <!-- pip: ros-jazzy-rclpy -->
  <!-- the demo and the benchmarks take a free ROS_DOMAIN_ID from it -->
  <exec_depend>domain_coordinator</exec_depend>  <!-- pip: ros-jazzy-domain-coordinator -->
  <!-- On every ROS 2 install, not on PyPI: sim_node publishes TF where tf2_msgs exists,
       and the launch files need launch and launch_ros. -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- Programs the launch files run: a terminal for teleop's keyboard (prefix:=auto in
       sim_teleop_record.launch.py) and `ros2 topic`, which sends and watches a goal:=X,Y
       (sim_avoidance.launch.py, demo_navigate.launch.py). -->
  <exec_depend>xterm</exec_depend>
  <exec_depend>ros2topic</exec_depend>

  <!-- Python libraries -->
  <exec_depend>python3-numpy</exec_depend>  <!-- pip: numpy -->
  <exec_depend>python3-yaml</exec_depend>  <!-- pip: PyYAML -->
  <exec_depend>python3-matplotlib</exec_depend>  <!-- pip: matplotlib -->
  <exec_depend>python3-rosbags-pip</exec_depend>  <!-- pip: rosbags -->
  <!-- pip only: mcap (no rosdep key: `pip install 'mcap>=1.2,<2'`) -->
  <!-- pip only: lz4 (no rosdep key for the Python binding: `pip install 'lz4>=4,<5'`) -->
  <!-- pip only: backports.zstd (no rosdep key; Python < 3.14 only:
       `pip install 'backports.zstd>=1,<2'`) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
