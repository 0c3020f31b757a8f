"""Fixtures for the node tests: rclpy (PyPI wheels) and the half_car_node binary.

Every test here speaks DDS, so tests/run.sh runs pytest inside tests/netns.sh (a private
network namespace with only loopback): nothing leaves the host, nothing reaches a live graph.
"""

import math
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# HALF_CAR_NODE_BIN runs the tests against another build (e.g. an older commit's, to see which
# tests fail there).
NODE_BIN = Path(os.environ.get("HALF_CAR_NODE_BIN") or ROOT / "target" / "release" / "half_car_node")



def _require_netns():
    # Guard: never open DDS sockets outside the private namespace (the batch tests that share
    # this conftest need no DDS and run anywhere).
    if os.environ.get("HALF_CAR_NETNS") != "1":
        pytest.exit("the node tests speak DDS: run them through tests/run.sh (inside tests/netns.sh)", returncode=3)


@pytest.fixture(scope="session")
def ros():
    _require_netns()
    import rclpy
    rclpy.init()
    node = rclpy.create_node("half_car_test_probe")
    yield node
    node.destroy_node()
    rclpy.shutdown()


def spin_for(node, seconds, until=None):
    """Spin `node` for `seconds` of wall time, or until `until()` is true; returns until()'s last value."""
    import rclpy
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
        if until is not None and until():
            return True
    return until() if until is not None else None


def node_names(probe):
    return {(ns.rstrip("/") + "/" + n) if ns != "/" else "/" + n for n, ns in probe.get_node_names_and_namespaces()}


class NodeProcess:
    def __init__(self, proc, fqn, log_path):
        self.proc = proc
        self.fqn = fqn
        self.log_path = log_path

    def log(self):
        return Path(self.log_path).read_text(errors="replace")

    def terminate(self, timeout=10.0):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise


@pytest.fixture
def start_node(ros, tmp_path):
    """start_node(*ros_args, fqn='/half_car') starts the node binary and waits until it is on the graph.

    `exe`, `env` and `cwd` start another copy of it (the colcon-installed one, test_colcon.py)."""
    started = []

    def start(*ros_args, fqn="/half_car", wait=True, exe=NODE_BIN, env=None, cwd=ROOT):
        assert Path(exe).exists(), f"{exe} missing: cargo build --release --bins"
        log_path = tmp_path / f"node{len(started)}.log"
        log = open(log_path, "w")
        # Recordings (record.enabled defaults to true) go to the test's folder, not the repo.
        rec = f"record.path:={tmp_path / f'node{len(started)}.mcap'}"
        proc = subprocess.Popen([str(exe), "--ros-args", "-p", "status_period_s:=1.0", "-p", rec, *ros_args],
                                stdout=log, stderr=subprocess.STDOUT, cwd=cwd, env=env)
        n = NodeProcess(proc, fqn, log_path)
        started.append(n)
        if wait:
            ok = spin_for(ros, 15.0, lambda: fqn in node_names(ros) or proc.poll() is not None)
            assert proc.poll() is None, f"node exited early:\n{n.log()}"
            assert ok, f"{fqn} did not appear on the graph:\n{n.log()}"
        return n

    yield start
    for n in started:
        if n.proc.poll() is None:
            n.terminate()


def reliable(depth=10):
    from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=depth)


class Collector:
    """Subscribe to a topic and keep every message with its receive time."""

    def __init__(self, node, msg_type, topic, depth=100):
        self.msgs = []
        self.times = []
        self.sub = node.create_subscription(msg_type, topic, self._cb, reliable(depth))
        self.node = node

    def _cb(self, m):
        self.msgs.append(m)
        self.times.append(time.monotonic())

    def wait(self, n=1, timeout=10.0):
        return spin_for(self.node, timeout, lambda: len(self.msgs) >= n)

    def close(self):
        self.node.destroy_subscription(self.sub)


@pytest.fixture
def collect(ros):
    made = []

    def make(msg_type, topic, depth=100):
        c = Collector(ros, msg_type, topic, depth)
        made.append(c)
        return c

    yield make
    for c in made:
        c.close()


def stamp_s(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def call(probe, srv_type, name, request, timeout=30.0):
    """Call a service synchronously from the probe node."""
    import rclpy
    client = probe.create_client(srv_type, name)
    try:
        assert client.wait_for_service(timeout_sec=timeout), f"service {name} not available"
        fut = client.call_async(request)
        rclpy.spin_until_future_complete(probe, fut, timeout_sec=timeout)
        assert fut.done(), f"no answer from {name}"
        return fut.result()
    finally:
        probe.destroy_client(client)


def finite(x):
    return isinstance(x, float) and math.isfinite(x)


def header(probe, shift_s=0.0, frame_id="road"):
    """A std_msgs Header stamped now on the probe's clock, shifted by `shift_s` seconds."""
    from std_msgs.msg import Header
    h = Header(stamp=probe.get_clock().now().to_msg(), frame_id=frame_id)
    ns = h.stamp.sec * 10**9 + h.stamp.nanosec + int(shift_s * 1e9)
    h.stamp.sec, h.stamp.nanosec = ns // 10**9, ns % 10**9
    return h


def matched(probe, pub, timeout=10.0):
    assert spin_for(probe, timeout, lambda: pub.get_subscription_count() > 0), "the node did not subscribe"


def publish_for(probe, pub, seconds, make, rate_hz=50.0):
    """Publish make() on `pub` at `rate_hz` for `seconds` of wall time, spinning the probe."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pub.publish(make())
        spin_for(probe, 1.0 / rate_hz)


def loop_status(diagnostics):
    """The key-values of the newest /diagnostics status of the plant loop in a Collector."""
    for arr in reversed(diagnostics.msgs):
        for s in arr.status:
            if s.name.endswith("plant loop"):
                return {v.key: v.value for v in s.values}
    return {}


def counted(probe, diagnostics, key, at_least, timeout=5.0):
    """Wait until /diagnostics counts `at_least` of `key`; the last value seen."""
    spin_for(probe, timeout, lambda: int(loop_status(diagnostics).get(key, "0")) >= at_least)
    return int(loop_status(diagnostics).get(key, "0"))


class RoadTopicPlant:
    """A node on road.source:=topic, a RoadProfile publisher matched to it, and collectors of
    its State and /diagnostics."""

    def __init__(self, probe, node, pub, states, diagnostics):
        self.probe, self.node, self.pub, self.states, self.diagnostics = probe, node, pub, states, diagnostics

    def sample(self, front, rear=None, shift_s=0.0):
        """A RoadProfile stamped now (+ shift_s); the rear given when `rear` is."""
        from half_car_msgs.msg import RoadProfile
        return RoadProfile(header=header(self.probe, shift_s), front=front, rear=0.0 if rear is None else rear,
                           has_rear=rear is not None)

    def publish(self, front, rear=None, shift_s=0.0):
        self.pub.publish(self.sample(front, rear, shift_s))

    def publish_for(self, seconds, front, rear=None, rate_hz=50.0):
        publish_for(self.probe, self.pub, seconds, lambda: self.sample(front, rear), rate_hz)

    def counted(self, key, at_least, timeout=5.0):
        return counted(self.probe, self.diagnostics, key, at_least, timeout)

    def status(self):
        return loop_status(self.diagnostics)


@pytest.fixture
def road_topic_plant(ros, start_node, collect):
    """road_topic_plant(*ros_args) starts a node that takes its road from /half_car/road and
    returns a RoadTopicPlant once the node has subscribed to the probe's publisher."""
    pubs = []

    def start(*ros_args):
        from diagnostic_msgs.msg import DiagnosticArray
        from half_car_msgs.msg import RoadProfile, State
        node = start_node("-p", "road.source:=topic", *ros_args)
        states = collect(State, "/half_car/state", depth=1000)
        diagnostics = collect(DiagnosticArray, "/diagnostics")
        pub = ros.create_publisher(RoadProfile, "/half_car/road", reliable())
        pubs.append(pub)
        matched(ros, pub)
        return RoadTopicPlant(ros, node, pub, states, diagnostics)

    yield start
    for pub in pubs:
        ros.destroy_publisher(pub)
