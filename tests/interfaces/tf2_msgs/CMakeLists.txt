# tf2_msgs for the tests' rclpy (the package registry has no wheel of it): the one message the
# plant publishes on /tf and /tf_static, built by tests/setup_env.sh as half_car_msgs is. A ROS
# install has the real package; this copy is never installed with the plant.
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
