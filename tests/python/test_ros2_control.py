"""ros2_control's way in (docs/ros_node.md, "ros2_control"): the plant serves the contract of
ros-controls' topic-based hardware interface (joint_state_topic_hardware_interface/
JointStateTopicSystem). This probe plays that plugin as its source does: it subscribes the state
topic with SensorDataQoS, publishes sensor_msgs/JointState commands with QoS(1), every joint of
its <ros2_control> block named, one effort per joint, stamped with its node's now()."""

import xml.etree.ElementTree as ET

from conftest import counted, loop_values, spin_for, spin_until, stamp_s
from half_car_msgs.msg import State
from sensor_msgs.msg import JointState
from test_standard_interfaces import by_stamp, description, params

JOINTS = ["front_suspension", "rear_suspension"]


def plugin_qos():
    """The plugin's QoS: rclcpp::QoS(1) for its commands, SensorDataQoS for the states it reads."""
    from rclpy.qos import QoSProfile, qos_profile_sensor_data
    return QoSProfile(depth=1), qos_profile_sensor_data


def command(ros, efforts, names=JOINTS, stamp=None):
    m = JointState(name=list(names), effort=[float(e) for e in efforts])
    m.header.stamp = stamp if stamp is not None else ros.get_clock().now().to_msg()
    return m


def ros2_control_block(urdf):
    blocks = urdf.root.findall("ros2_control")
    assert len(blocks) == 1, ET.tostring(urdf.root)[:500]
    b = blocks[0]
    hw = {p.get("name"): p.text for p in b.findall("hardware/param")}
    joints = {j.get("name"): ([c.get("name") for c in j.findall("command_interface")],
                              [s.get("name") for s in j.findall("state_interface")]) for j in b.findall("joint")}
    return b.find("hardware/plugin").text, hw, joints


def test_effort_commands_on_the_command_topic_drive_the_actuators(ros, start_node, collect):
    start_node("--params-file", "params/original.yaml", "-p", "road.source:=harmonic", "-p", "road.amplitude:=0.0",
               "-p", "ros2_control:=true", "-p", "actuator.max_force:=1000.0", "-p", "actuator_timeout_s:=0.5",
               "-p", "record.enabled:=false")
    urdf = description(ros, "/robot_description")
    plugin, hw, joints = ros2_control_block(urdf)
    assert plugin == "joint_state_topic_hardware_interface/JointStateTopicSystem"
    assert hw == {"joint_states_topic": "/robot_joint_states", "joint_commands_topic": "/robot_joint_commands",
                  "trigger_joint_command_threshold": "-1"}, hw
    assert joints == {j: (["effort"], ["position", "velocity", "effort"]) for j in JOINTS}, joints
    assert set(joints) <= set(urdf.joints), "the block's joints are the URDF's"

    cmd_qos, state_qos = plugin_qos()
    pub = ros.create_publisher(JointState, "/robot_joint_commands", cmd_qos)
    read = []
    sub = ros.create_subscription(JointState, "/robot_joint_states", read.append, state_qos)
    states = collect(State, "/half_car/state", depth=1000)
    own = collect(JointState, "/half_car/joint_states", depth=1000)
    from diagnostic_msgs.msg import DiagnosticArray
    diag = collect(DiagnosticArray, "/diagnostics")
    try:
        assert spin_until(ros, lambda: pub.get_subscription_count() > 0), "the plant does not read the command topic"
        # 600 N front; the rear's 1e6 N is saturated to actuator.max_force.
        def applied():
            return states.msgs and states.msgs[-1].front_actuator_force == 600.0
        assert spin_until(ros, lambda: (pub.publish(command(ros, [600.0, 1e6])), applied())[1], lambda: len(states.msgs))
        last = states.msgs[-1]
        assert last.rear_actuator_force == 1000.0, last.rear_actuator_force
        assert counted(ros, diag, "actuator_saturated", 1) >= 1

        # The state topic carries ~/joint_states' message: positions equal the State's extensions.
        assert spin_until(ros, lambda: len(read) >= 50 and len(own.msgs) >= 50, lambda: len(read))
        p = params(ros, "/half_car", "vehicle.lf", "vehicle.lr")
        st, js, mine = by_stamp(states.msgs), by_stamp(read), by_stamp(own.msgs)
        common = sorted(set(st) & set(js) & set(mine))
        assert len(common) >= 20, (len(st), len(js), len(mine))
        for key in common:
            s, j = st[key], js[key]
            assert list(j.name) == list(mine[key].name) and list(j.position) == list(mine[key].position)
            ext = [s.body_z - p["vehicle.lf"] * s.body_pitch - s.front_wheel_z,
                   s.body_z + p["vehicle.lr"] * s.body_pitch - s.rear_wheel_z]
            for k, name in enumerate(JOINTS):
                i = list(j.name).index(name)
                assert abs(j.position[i] - ext[k]) < 1e-9, (name, j.position[i], ext[k])

        # Silence: the force drops to zero after actuator_timeout_s, counted once.
        t_sent = stamp_s(ros.get_clock().now().to_msg())
        assert spin_until(ros, lambda: states.msgs[-1].front_actuator_force == 0.0, lambda: len(states.msgs),
                          lambda: stamp_s(states.msgs[-1].header.stamp) > t_sent + 5.0), "no timeout"
        assert counted(ros, diag, "actuator_timed_out", 1) >= 1

        # A command that does not name the suspension joints is refused and counted, with why.
        before = int(loop_values(diag.msgs[-1]).get("actuator_rejected_undecodable", "0"))
        for bad in (command(ros, [1.0, 2.0], names=["a", "b"]), command(ros, [1.0], names=JOINTS)):
            pub.publish(bad)
            spin_for(ros, 0.3)
        assert counted(ros, diag, "actuator_rejected_undecodable", before + 2) >= before + 2
        assert all(m.front_actuator_force == 0.0 for m in states.msgs[-5:])
    finally:
        ros.destroy_publisher(pub)
        ros.destroy_subscription(sub)


def test_off_by_default_no_block_and_no_command_reader(ros, start_node):
    # In a namespace of its own: the topics are global, and a plant of an earlier test may still
    # be leaving the graph.
    start_node("-r", "__ns:=/off_default", "-p", "record.enabled:=false", fqn="/off_default/half_car")
    urdf = description(ros, "/off_default/robot_description")
    assert not urdf.root.findall("ros2_control")
    ours = lambda infos: [i for i in infos if i.node_namespace == "/off_default"]
    assert not ours(ros.get_subscriptions_info_by_topic("/robot_joint_commands"))
    assert not ours(ros.get_publishers_info_by_topic("/robot_joint_states"))
    # The node is on the graph with its other endpoints (the check above can fail).
    assert ours(ros.get_subscriptions_info_by_topic("/off_default/half_car/actuator_force"))


def test_lockstep_takes_commands_stamped_with_the_controller_managers_now(ros, start_node):
    """In lockstep, a controller manager on sim time (use_sim_time, update_rate 1/sync.period_s)
    runs one cycle per period, woken by the /clock of the period's start: its now(), the stamp
    of its command, is that start, the stamp the period waits for. Each State (sent at its
    period's start) is answered here as that cycle's write() would be; the plant must advance
    and apply the efforts."""
    start_node("-p", "ros2_control:=true", "-p", "sync.mode:=lockstep", "-p", "sync.period_s:=0.01",
               "-p", "record.enabled:=false", "-p", "stop_after_s:=100.0")
    cmd_qos, _ = plugin_qos()
    pub = ros.create_publisher(JointState, "/robot_joint_commands", cmd_qos)
    assert spin_until(ros, lambda: pub.get_subscription_count() > 0), "the plant does not read the command topic"
    states = []

    def on_state(m):
        states.append(m)
        pub.publish(command(ros, [250.0, -250.0], stamp=m.header.stamp))
    from conftest import reliable
    state_sub = ros.create_subscription(State, "/half_car/state", on_state, reliable(1000))
    try:
        assert spin_until(ros, lambda: len({(m.header.stamp.sec, m.header.stamp.nanosec) for m in states}) >= 60, lambda: len(states)), \
            f"lockstep did not advance on the plugin's commands ({len(states)} States)"
        # Period k's State shows the force of the command that opened period k-1. (A State sent
        # again after sync.timeout_s on a loaded machine repeats its stamp: once each here.)
        seen = {}
        for m in states:
            seen.setdefault((m.header.stamp.sec, m.header.stamp.nanosec), m)
        periods = sorted(seen.values(), key=lambda m: stamp_s(m.header.stamp))[:60]
        forces = [(stamp_s(m.header.stamp), m.front_actuator_force, m.rear_actuator_force) for m in periods]
        assert all((f, r) == (250.0, -250.0) for _, f, r in forces[1:]), forces[:10]
        t = [s for s, _, _ in forces]
        assert len(t) >= 50 and all(abs(b - a - 0.01) < 1e-9 for a, b in zip(t, t[1:])), t[:5]
    finally:
        ros.destroy_subscription(state_sub)
        ros.destroy_publisher(pub)


def test_remaps_that_put_two_topics_on_one_name_are_refused(start_node):
    # The plant would read its own joint states as commands.
    node = start_node("-p", "ros2_control:=true", "-r", "/robot_joint_states:=/robot_joint_commands", wait=False)
    code = node.wait(running=False)
    assert code == 2, (code, node.log())
    assert "/robot_joint_states and /robot_joint_commands on one name, /robot_joint_commands" in node.log(), node.log()
