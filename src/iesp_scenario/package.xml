<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>iesp_scenario</name>
  <version>0.1.0</version>
  <description>Scenarios of the IESP project: the scenario file schema (pydantic, JSON Schema), the scenario node (path, burst, run summary) and the run metrics.</description>
  <maintainer email="iesp-maintainers@example.com">IESP maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- the car file and tyre models (iesp_vehicle_sim) and the driver's path and pedals (iesp_autopilot) -->
  <exec_depend>iesp_common</exec_depend>
  <exec_depend>iesp_vehicle_sim</exec_depend>
  <exec_depend>iesp_autopilot</exec_depend>
  <exec_depend>iesp_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- scikit-fuzzy, mcap and rosbags come from PyPI (requirements/base.txt): no rosdep keys -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
