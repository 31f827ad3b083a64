<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mount_analysis</name>
  <version>0.1.0</version>
  <description>
    Analysis and simulation of powertrain (engine) mounting systems: rigid-body modes, torque
    roll axis (TRA) decoupling with non-proportional damping, frequency and time response, and
    an rclpy node that streams the simulated response and records MCAP logs.
  </description>
  <maintainer email="mount-analysis@example.com">mount_analysis maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosidl_runtime_py</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- Keys upstream rosdep lacks (python3-mcap-pip, python3-threadpoolctl) are defined in
       rosdep/mount_analysis.yaml; mcap-ros2-support is upstream's pip key. -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-threadpoolctl</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>domain_coordinator</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
