<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lgpf_bringup</name>
  <version>0.1.0</version>
  <description>The whole LGPF graph: its one description, lgpf-up, deployment on robot hosts, bags and replay, every launch file and the swarm's parameter files.</description>
  <maintainer email="lgpf@example.com">LGPF developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>lgpf_ros</exec_depend>
  <exec_depend>lgpf_sim</exec_depend>
  <exec_depend>lgpf_policy</exec_depend>
  <exec_depend>lgpf_pattern_synth</exec_depend>
  <exec_depend>lgpf_robot_bridge</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
