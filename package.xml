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

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
