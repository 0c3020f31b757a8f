<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- The node as a ROS 2 package: colcon builds it with colcon-ros-cargo, which runs
     cargo-ament-build (binaries to lib/half_car/, [package.metadata.ros] of Cargo.toml to
     share/half_car/). Name, version and license follow Cargo.toml. -->
<package format="3">
  <name>half_car</name>
  <version>0.1.0</version>
  <description>Half-car suspension plant with inerter-based energy sinks (IDES/INES): ROS 2 node and offline tools</description>
  <maintainer email="half-car@example.invalid">half_car maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- The messages the node speaks (it encodes them itself, in pure Rust: nothing to link). -->
  <exec_depend>half_car_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <!-- The standard interfaces: /tf, ~/imu, ~/joint_states, robot_description. -->
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <!-- The services it serves: ~/pause, ~/resume (Trigger), the managed node's lifecycle services. -->
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <!-- ros2 launch half_car plant.launch.py (launch/): -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>launch_xml</exec_depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
