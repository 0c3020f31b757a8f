"""The standard interfaces (docs/ros_node.md, "Standard interfaces") against the plant's own State
at the same stamp: /tf (REP 105 odom -> base_link, the suspension, absorber and tyre joints),
sensor_msgs/Imu (REP 145 specific force), sensor_msgs/JointState and the URDF on
robot_description, which names the joints and carries the vehicle's masses; frame prefixes; the
switches that turn them off; and their recording."""

import math
import xml.etree.ElementTree as ET

import pytest

from conftest import Collector, spin_until
from half_car_msgs.msg import Metrics, State
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

TOL = 1e-9


def latched():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                      history=HistoryPolicy.KEEP_LAST, depth=1)


class Description:
    """The URDF on robot_description, parsed."""

    def __init__(self, text):
        self.root = ET.fromstring(text)
        self.joints = {j.get("name"): j for j in self.root.findall("joint")}
        self.links = {ln.get("name"): ln for ln in self.root.findall("link")}

    def mass(self, link):
        return float(self.links[link].find("inertial/mass").get("value"))

    def origin(self, joint):
        return [float(v) for v in self.joints[joint].find("origin").get("xyz").split()]

    def axis(self, joint):
        return [float(v) for v in self.joints[joint].find("axis").get("xyz").split()]

    def moving(self):
        return sorted(n for n, j in self.joints.items() if j.get("type") == "prismatic")


def description(ros, topic):
    got = []
    sub = ros.create_subscription(String, topic, got.append, latched())
    try:
        assert spin_until(ros, lambda: got, stall_s=30.0), f"nothing on {topic} (transient local)"
    finally:
        ros.destroy_subscription(sub)
    return Description(got[0].data)


def params(ros, fqn, *names):
    from rcl_interfaces.srv import GetParameters
    from conftest import call
    r = call(ros, GetParameters, f"{fqn}/get_parameters", GetParameters.Request(names=list(names)))
    return {n: {1: v.bool_value, 2: v.integer_value, 3: v.double_value, 4: v.string_value}.get(v.type)
            for n, v in zip(names, r.values)}


def p_iphi(ros):
    return params(ros, "/half_car", "vehicle.i_phi")["vehicle.i_phi"]


def by_stamp(msgs, stamp_of=lambda m: m.header.stamp):
    return {(stamp_of(m).sec, stamp_of(m).nanosec): m for m in msgs}


def quat_pitch(phi):
    return (0.0, math.sin(phi / 2), 0.0, math.cos(phi / 2))


@pytest.mark.parametrize("absorber", ["ides", "original"])
def test_tf_imu_and_joint_states_equal_the_state_at_the_same_stamp(ros, start_node, absorber):
    start_node("-p", f"absorber:={absorber}", "-p", "publish_rate_hz:=100.0", "-p", "record.enabled:=false",
               "-p", "actuator.max_force:=5000.0")
    fqn = "/half_car"
    p = params(ros, fqn, "vehicle.lf", "vehicle.lr", "vehicle.ms", "vehicle.g", "front.mu", "rear.mu", "front.k",
               "rear.k", "front.c", "rear.c", "speed")
    urdf = description(ros, "/robot_description")
    states = Collector(ros, State, f"{fqn}/state", depth=500)
    metrics = Collector(ros, Metrics, f"{fqn}/metrics", depth=500)
    imus = Collector(ros, Imu, f"{fqn}/imu", depth=500)
    joints = Collector(ros, JointState, f"{fqn}/joint_states", depth=500)
    tfs = Collector(ros, TFMessage, "/tf", depth=500)
    from rclpy.qos import DurabilityPolicy
    tf_static = []
    q = latched()
    q.durability = DurabilityPolicy.TRANSIENT_LOCAL
    static_sub = ros.create_subscription(TFMessage, "/tf_static", tf_static.append, q)
    assert spin_until(ros, lambda: min(len(c.msgs) for c in (states, metrics, imus, joints, tfs)) >= 150 and tf_static,
                      lambda: sum(len(c.msgs) for c in (states, metrics, imus, joints, tfs)))
    ros.destroy_subscription(static_sub)
    st, me, im, js = by_stamp(states.msgs), by_stamp(metrics.msgs), by_stamp(imus.msgs), by_stamp(joints.msgs)
    tf = by_stamp(tfs.msgs, lambda m: m.transforms[0].header.stamp)
    common = sorted(set(st) & set(me) & set(im) & set(js) & set(tf))
    assert len(common) >= 100, (len(common), len(st), len(tf))

    # The URDF: the joints JointState names, prismatic along -z, the vehicle's masses.
    node_joints = ["front_absorber", "rear_absorber"] if absorber != "original" else []
    want_joints = sorted(["front_suspension", "rear_suspension", "front_tyre", "rear_tyre", *node_joints])
    assert urdf.moving() == want_joints, urdf.moving()
    assert all(urdf.axis(j) == [0.0, 0.0, -1.0] for j in want_joints)
    assert (urdf.mass("base_link"), urdf.mass("front_wheel"), urdf.mass("rear_wheel")) == \
        (p["vehicle.ms"], p["front.mu"], p["rear.mu"])
    inertia = {k: float(v) for k, v in urdf.links["base_link"].find("inertial/inertia").attrib.items()}
    ixx, iyy, izz = inertia["ixx"], inertia["iyy"], inertia["izz"]
    assert iyy == p_iphi(ros) and ixx <= iyy + izz and iyy <= ixx + izz and izz <= ixx + iyy, inertia
    assert not set(urdf.links) & set(urdf.joints), set(urdf.links) & set(urdf.joints)
    ride = -urdf.origin("front_suspension")[2]
    radius = -urdf.origin("front_tyre")[2]
    assert urdf.origin("front_suspension")[0] == p["vehicle.lf"] and urdf.origin("rear_suspension")[0] == -p["vehicle.lr"]
    # The IMU sits at the centre of mass (the fixed part of the tree).
    (imu_tf,) = [t for m in tf_static for t in m.transforms if t.child_frame_id == "imu_link"]
    assert imu_tf.header.frame_id == "base_link"
    assert [imu_tf.transform.translation.x, imu_tf.transform.translation.y, imu_tf.transform.translation.z] == [0, 0, 0]

    x0 = None
    for key in common:
        s, m, i, j, t = st[key], me[key], im[key], js[key], tf[key]
        corner = [s.body_z - p["vehicle.lf"] * s.body_pitch, s.body_z + p["vehicle.lr"] * s.body_pitch]
        corner_v = [s.body_vz - p["vehicle.lf"] * s.body_pitch_rate, s.body_vz + p["vehicle.lr"] * s.body_pitch_rate]
        wheel, wheel_v = [s.front_wheel_z, s.rear_wheel_z], [s.front_wheel_vz, s.rear_wheel_vz]
        node = [s.front_node_z, s.rear_node_z]
        road = [s.front_road_z, s.rear_road_z]
        act = [s.front_actuator_force, s.rear_actuator_force]
        ext = {f"{a}_suspension": corner[k] - wheel[k] for k, a in enumerate(["front", "rear"])}
        ext.update({f"{a}_tyre": wheel[k] - road[k] for k, a in enumerate(["front", "rear"])})
        if node_joints:
            ext.update({f"{a}_absorber": corner[k] - node[k] for k, a in enumerate(["front", "rear"])})
        # tf: odom -> base_link carries the heave above the ride height, the pitch, and x forward.
        frames = {tr.child_frame_id: tr for tr in t.transforms}
        b = frames["base_link"]
        assert b.header.frame_id == "odom"
        assert abs(b.transform.translation.z - (radius + ride + s.body_z)) < TOL
        assert abs(b.transform.translation.y) == 0.0
        r = b.transform.rotation
        assert max(abs(a - e) for a, e in zip((r.x, r.y, r.z, r.w), quat_pitch(s.body_pitch))) < TOL
        # (Time differences in integers: wall-clock stamps as floats keep only ~0.1 us.)
        x_now, t_now = b.transform.translation.x, (s.header.stamp.sec, s.header.stamp.nanosec)
        if x0 is None:
            x0, t0 = x_now, t_now
        dt = (t_now[0] - t0[0]) + (t_now[1] - t0[1]) * 1e-9
        assert abs((x_now - x0) - p["speed"] * dt) < 1e-6, ("x is the distance travelled at the speed", x_now - x0, dt)
        # The joints' frames: URDF origin + axis * position, position = the State's extension.
        for name, (parent, child) in {"front_suspension": ("base_link", "front_wheel"),
                                      "rear_suspension": ("base_link", "rear_wheel"),
                                      "front_tyre": ("front_wheel", "front_contact"),
                                      "rear_tyre": ("rear_wheel", "rear_contact"),
                                      **({"front_absorber": ("base_link", "front_absorber_node"),
                                          "rear_absorber": ("base_link", "rear_absorber_node")} if node_joints else {})}.items():
            f = frames[child]
            assert f.header.frame_id == parent
            o = urdf.origin(name)
            got = [f.transform.translation.x, f.transform.translation.y, f.transform.translation.z]
            want = [o[0], o[1], o[2] - ext[name]]
            assert max(abs(a - w) for a, w in zip(got, want)) < TOL, (name, got, want)
        assert set(frames) == {"base_link", "front_wheel", "rear_wheel", "front_contact", "rear_contact",
                               *[f"{j}_node" for j in node_joints]}
        # JointState: positions = extensions; suspension effort = actuator - spring - damper (N,
        # positive extends: the actuator's sign).
        pos = dict(zip(j.name, j.position))
        vel = dict(zip(j.name, j.velocity))
        eff = dict(zip(j.name, j.effort))
        assert sorted(j.name) == want_joints
        for name in want_joints:
            assert abs(pos[name] - ext[name]) < TOL, (name, pos[name], ext[name])
        for k, a in enumerate(["front", "rear"]):
            v = corner_v[k] - wheel_v[k]
            assert abs(vel[f"{a}_suspension"] - v) < TOL
            want_effort = act[k] - p[f"{a}.k"] * ext[f"{a}_suspension"] - p[f"{a}.c"] * v
            assert abs(eff[f"{a}_suspension"] - want_effort) < 1e-6 * max(1.0, abs(want_effort)), (a, eff, want_effort)
        # Imu: specific force R^T (a + g) at the centre of mass, pitch rate, pitch.
        f_up = m.body_vertical_accel + p["vehicle.g"]
        la = i.linear_acceleration
        assert abs(la.x + f_up * math.sin(s.body_pitch)) < TOL and la.y == 0.0
        assert abs(la.z - f_up * math.cos(s.body_pitch)) < TOL
        assert abs(i.angular_velocity.y - s.body_pitch_rate) < TOL and i.angular_velocity.x == i.angular_velocity.z == 0
        o = i.orientation
        assert max(abs(a - e) for a, e in zip((o.x, o.y, o.z, o.w), quat_pitch(s.body_pitch))) < TOL
        assert i.header.frame_id == "imu_link"
        # Known covariances (not all zero, which the message reads as unknown; not -1: all provided).
        for cov in (i.orientation_covariance, i.angular_velocity_covariance, i.linear_acceleration_covariance):
            assert cov[0] > 0 and cov[4] > 0 and cov[8] > 0
    for c in (states, metrics, imus, joints, tfs):
        c.close()


def test_at_rest_the_imu_reads_plus_g_up(ros, start_node):
    # A flat road (harmonic of zero amplitude): the plant stays at rest.
    start_node("-p", "road.source:=harmonic", "-p", "road.amplitude:=0.0", "-p", "record.enabled:=false")
    imus = Collector(ros, Imu, "/half_car/imu")
    assert imus.wait(20)
    g = params(ros, "/half_car", "vehicle.g")["vehicle.g"]
    for i in imus.msgs[-10:]:
        assert (i.linear_acceleration.x, i.linear_acceleration.y, i.linear_acceleration.z) == (0.0, 0.0, g)
    imus.close()


def test_frames_take_the_namespace_or_frame_prefix_and_each_interface_has_its_switch(ros, start_node, collect):
    start_node("-r", "__ns:=/car1", "-p", "record.enabled:=false", fqn="/car1/half_car")
    tfs = collect(TFMessage, "/tf")
    assert tfs.wait(5)
    frames = {(t.header.frame_id, t.child_frame_id) for m in tfs.msgs for t in m.transforms}
    assert ("car1/odom", "car1/base_link") in frames and ("car1/base_link", "car1/front_wheel") in frames, frames
    assert description(ros, "/car1/robot_description").moving()  # robot_description is in the namespace
    urdf = description(ros, "/car1/robot_description")
    assert "car1/base_link" in urdf.links
    imus = collect(Imu, "/car1/half_car/imu")
    assert imus.wait(3) and imus.msgs[-1].header.frame_id == "car1/imu_link"


def test_an_explicit_frame_prefix_and_the_switches(ros, start_node):
    n = start_node("-r", "__node:=switched", "-p", "frame_prefix:=truck/", "-p", "publish.imu:=false",
                   "-p", "publish.joint_states:=false", "-p", "record.enabled:=false", fqn="/switched")
    tfs = Collector(ros, TFMessage, "/tf")
    assert spin_until(ros, lambda: any(t.header.frame_id.startswith("truck/") for m in tfs.msgs for t in m.transforms),
                      lambda: len(tfs.msgs)), "no truck/ frames on /tf"
    assert {t.header.frame_id for m in tfs.msgs for t in m.transforms} >= {"truck/odom", "truck/base_link"}
    tfs.close()
    # Its State is on the graph, its Imu and JointState publishers are not.
    assert spin_until(ros, lambda: ros.get_publishers_info_by_topic("/switched/state"))
    assert ros.get_publishers_info_by_topic("/switched/imu") == []
    assert ros.get_publishers_info_by_topic("/switched/joint_states") == []
    assert n.terminate() == 0
    for bad in ["/abs/", "a b/", "x" * 300 + "/", "a//b/", "car1", "../", "a/./"]:
        n = start_node("-p", f"frame_prefix:={bad}", wait=False)
        assert n.wait(running=False) == 2 and "frame_prefix" in n.log(), n.log()


def test_the_recording_holds_the_standard_topics(ros, start_node, tmp_path):
    from _recording import mcap_messages
    n = start_node("-p", "use_sim_time:=true", "-p", "real_time_factor:=0.0", "-p", "stop_after_s:=1.0", wait=False)
    assert n.wait(stop_after_s=1.0) == 0, n.log()
    topics = {}
    for topic, _, _, _ in mcap_messages(tmp_path / "node0.mcap"):
        topics[topic] = topics.get(topic, 0) + 1
    assert topics.get("/tf", 0) >= 90 and topics.get("/half_car/imu", 0) >= 90, topics
    assert topics.get("/half_car/joint_states", 0) >= 90 and topics.get("/tf_static") == 1, topics
    assert topics.get("/robot_description") == 1, topics
