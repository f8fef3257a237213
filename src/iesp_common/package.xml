<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>iesp_common</name>
  <version>0.1.0</version>
  <description>Shared ROS-free pieces of the IESP project: wheel order, the scikit-fuzzy compiler used by every fuzzy ECU, the load-transfer estimate (eq. 4-8), and the process supervisor that starts a node graph.</description>
  <maintainer email="iesp-maintainers@example.com">IESP maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- iesp_common.ros only (the rest of the package is ROS-free) -->
  <exec_depend>iesp_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- scikit-fuzzy, mcap and rosbags come from PyPI (requirements/base.txt): no rosdep keys -->
  <!-- pydantic 2 (iesp_common.schema) too: the rosdep key python3-pydantic is pydantic 1 on Ubuntu 24.04 -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
