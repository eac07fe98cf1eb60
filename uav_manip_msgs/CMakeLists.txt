cmake_minimum_required(VERSION 3.8)
project(uav_manip_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)

# The installed libraries find each other without LD_LIBRARY_PATH: the type-support
# libraries in lib/ and the Python extensions in lib/pythonX.Y/site-packages/uav_manip_msgs/
# (so a PYTHONPATH entry alone imports the package, as with the ROS wheels of a venv).
set(CMAKE_INSTALL_RPATH "$ORIGIN;$ORIGIN/../../..")

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/DroneWaypoints.msg"
  "srv/PlanManipulation.srv"
  "action/PlanManipulation.action"
  DEPENDENCIES geometry_msgs nav_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
