# ros2_control's side of the half-car (docs/ros_node.md, "ros2_control"): a controller manager
# whose hardware is the plant, reached through the topic-based hardware interface
# (joint_state_topic_hardware_interface/JointStateTopicSystem). The hardware is described by the
# <ros2_control> block of the URDF the plant publishes on robot_description when it runs with
# ros2_control:=true; ros2_control_node reads it from there (Jazzy's controller manager
# subscribes robot_description).
#
# Not a parameter file of the plant: give it to ros2_control_node, e.g.
#   ros2 run controller_manager ros2_control_node --ros-args --params-file params/ros2_control_controllers.yaml
#   ros2 run controller_manager spawner suspension_effort_controller joint_state_broadcaster
# then command the two actuator forces (N, positive extends the suspension):
#   ros2 topic pub /suspension_effort_controller/commands std_msgs/msg/Float64MultiArray "{data: [200.0, -200.0]}"
controller_manager:
  ros__parameters:
    # Hz. In lockstep (sync.mode lockstep) make it 1/sync.period_s: on sim time the manager
    # runs one cycle per period, and its commands carry its now(), the period's start.
    update_rate: 100
    use_sim_time: true
    suspension_effort_controller:
      type: effort_controllers/JointGroupEffortController
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

suspension_effort_controller:
  ros__parameters:
    use_sim_time: true
    joints:
      - front_suspension
      - rear_suspension
