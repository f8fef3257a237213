cmake_minimum_required(VERSION 3.16)
project(iesp_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/WheelSpeeds.msg"
  "msg/Steering.msg"
  "msg/DriverCommand.msg"
  "msg/EspCommand.msg"
  "msg/EspDiagnostics.msg"
  "msg/ActuatorCommand.msg"
  "msg/ScenarioEvent.msg"
  "msg/ScenarioEvents.msg"
  "msg/VehicleState.msg"
  "msg/TrajectorySegment.msg"
  "msg/Trajectory.msg"
  "msg/PlantStatus.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
