"""Fixtures for the node tests: rclpy (PyPI wheels) and the half_car_node binary.

Every test here speaks DDS, so tests/run.sh runs pytest inside tests/netns.sh (a private
network namespace with only loopback): nothing leaves the host, nothing reaches a live graph.
"""

import math
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# The colcon install space and its sourced environment (test_colcon.py, test_launch.py).
pytest_plugins = ["_colcon"]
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


# How long a wait may see no progress before it fails. Waits end on what the test waits for, never
# on a fixed window: a busy machine makes a test slower, not red (tests/run.sh --load N). A wait
# fails only when the thing it watches has stopped moving for this long.
STALL_S = float(os.environ.get("HALF_CAR_TEST_STALL_S", "60"))
# The last resort of a wait whose progress never stops but whose condition never comes: a test
# bounds that in its own terms (so many messages, so much simulated time); this only makes sure
# no test hangs for good.
MAX_WAIT_S = float(os.environ.get("HALF_CAR_TEST_MAX_WAIT_S", "600"))


def spin_for(node, seconds, until=None):
    """Spin `node` for `seconds` of wall time, or until `until()` is true; returns until()'s last value.

    For a fixed pause (let what is in flight arrive; a time in which nothing may happen). To wait
    for something, use spin_until: a window of wall time is no bound on a loaded machine."""
    import rclpy
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
        if until is not None and until():
            return True
    return until() if until is not None else None


def spin_until(node, until, progress=None, give_up=None, stall_s=None):
    """Spin `node` until `until()` is true; returns until()'s last value. Gives up when
    `give_up()` is true (the bound in the product's own terms: so many messages, so much
    simulated time, after which the answer is wrong, not late), or once `progress()` (what moves
    while the wait is on its way: a count of messages, a simulated time) has not changed for
    `stall_s` seconds (STALL_S); without `progress`, after `stall_s` in all."""
    import rclpy
    return _wait(lambda: rclpy.spin_once(node, timeout_sec=0.01), until, progress, give_up, stall_s)


def wait_until(until, progress=None, give_up=None, stall_s=None):
    """spin_until without a ROS node to spin (files, processes): polls every 50 ms."""
    return _wait(lambda: time.sleep(0.05), until, progress, give_up, stall_s)


def _wait(poll, until, progress, give_up, stall_s):
    stall_s = STALL_S if stall_s is None else stall_s
    last = progress() if progress is not None else None
    began = moved = time.monotonic()
    while not until():
        if give_up is not None and give_up():
            break
        poll()
        if progress is not None:
            now = progress()
            if now != last:
                last, moved = now, time.monotonic()
        if time.monotonic() - moved > stall_s or time.monotonic() - began > MAX_WAIT_S:
            break
    return until()


def node_names(probe):
    return {(ns.rstrip("/") + "/" + n) if ns != "/" else "/" + n for n, ns in probe.get_node_names_and_namespaces()}


# The node's status line (every status_period_s, 1 s in these tests): "t = 12.000 s, real-time factor ...".
STATUS_T = re.compile(r"\bt = ([0-9.]+) s, real-time factor")


def log_progress(text, running=True):
    """What a node's log shows of its progress: the simulated time of its newest status line and
    how many kinds of line it wrote (a line's kind: its text with the numbers left out). With
    running=False only the kinds: a stopping node's loop must not go on; its shutdown lines say
    what it does. A line that only repeats is no progress: a status line every second while the
    plant stands still, a lockstep plant's warning every second that it still waits."""
    lines = text.splitlines()
    status = [m.group(1) for m in map(STATUS_T.search, lines) if m]
    kinds = len({re.sub(r"[0-9][0-9.e+-]*", "#", line) for line in lines})
    return (status[-1] if status else None, kinds) if running else kinds


def processes_with(marker, place="cmdline"):
    """(pid, command line) of every live process (not this one, no zombie) whose command line,
    or with place="environ" whose environment, holds `marker`."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            where = (d / place).read_bytes()
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if marker.encode() in where and state != "Z":
            found.append((int(d.name), cmd.strip()))
    return found


def cpu_ticks(pid):
    """CPU time a process has used so far (clock ticks; 0 once it is gone): progress while it
    works toward something that shows nowhere else yet."""
    try:
        return sum(map(int, Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[11:13]))
    except OSError:
        return 0


def wait_exit(proc, progress, give_up=None, stall_s=None):
    """`proc`'s exit code once it ends; fails (killing it) when `progress()` has not changed for
    `stall_s` seconds (STALL_S by default), or once `give_up()` holds: a run that is slow is
    waited for, one that hangs or runs on is not."""
    stall_s = STALL_S if stall_s is None else stall_s
    if not wait_until(lambda: proc.poll() is not None, progress, give_up, stall_s):
        why = "ran past its bound" if give_up is not None and give_up() else \
            f"made no progress for {stall_s:g} s (or ran past MAX_WAIT_S, {MAX_WAIT_S:g} s)"
        # SIGTERM first: a node killed outright stays on the graph until its DDS lease ends
        # (about 50 s), and its services there left the next test's calls unanswered.
        proc.terminate()
        try:
            proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        raise AssertionError(f"pid {proc.pid} {why} and was stopped")
    return proc.returncode


class NodeProcess:
    def __init__(self, proc, fqn, log_path):
        self.proc = proc
        self.fqn = fqn
        self.log_path = log_path

    def log(self):
        return Path(self.log_path).read_text(errors="replace")

    def progress(self, running=True):
        return log_progress(self.log(), running)

    def wait(self, stall_s=None, running=True, stop_after_s=None):
        """The exit code once the node ends by itself; fails when its simulated time (status lines)
        and the rest of its log stood still for `stall_s` s (STALL_S), or, for a run given
        `stop_after_s`, once its status lines show it ran 2 simulated s past that. running=False
        for a node that must end without running on (after a signal, or refusing to start)."""
        def ran_past():
            t = self.progress()[0]
            return t is not None and float(t) > stop_after_s + 2.0
        try:
            return wait_exit(self.proc, lambda: self.progress(running), ran_past if stop_after_s is not None else None,
                             stall_s)
        except AssertionError as e:
            raise AssertionError(f"{e}:\n{self.log()[-3000:]}") from None

    def terminate(self):
        """SIGTERM, then the exit code once the node has finished (its recording closed); fails when
        its log says nothing new but status lines for STALL_S (its loop went on, or it hangs)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        return self.wait(running=False)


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
            ok = spin_until(ros, lambda: fqn in node_names(ros) or proc.poll() is not None)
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
        self.unix_times = []   # time.time() at receipt (the clock of wall-clock stamps)
        self.sent_ns = []      # the DDS source timestamp: when the writer wrote it (system clock), ns
        self.sub = node.create_subscription(msg_type, topic, self._cb, reliable(depth))
        self.node = node

    def _cb(self, m, info):
        self.msgs.append(m)
        self.unix_times.append(time.time())
        self.sent_ns.append(info["source_timestamp"])

    def clear(self):
        for x in (self.msgs, self.unix_times, self.sent_ns):
            x.clear()

    def wait(self, n=1, stall_s=None):
        """True once `n` messages are here; False when none came for `stall_s` s (STALL_S)."""
        return spin_until(self.node, lambda: len(self.msgs) >= n, lambda: len(self.msgs), stall_s=stall_s)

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


def call(probe, srv_type, name, request, timeout=None):
    """Call a service synchronously from the probe node."""
    import rclpy
    timeout = STALL_S if timeout is None else timeout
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


def matched(probe, pub):
    assert spin_until(probe, lambda: pub.get_subscription_count() > 0), "the node did not subscribe"


def publish_until(probe, pub, make, until, progress, give_up=None, rate_hz=50.0, stall_s=None):
    """Publish make() on `pub` at about `rate_hz` (of wall time), spinning the probe, until
    `until()`; gives up as spin_until does. Returns until()'s last value."""
    def poll():
        pub.publish(make())
        spin_for(probe, 1.0 / rate_hz)
    return _wait(poll, until, progress, give_up, stall_s)


def unexplained_gaps(stamps_s, period_s, skipped_s, step_s=1e-3):
    """The gaps between consecutive wall-clock stamps that no busy machine explains: a stamp
    repeated, backwards or short of one period; a longer gap that is no stall (the node leaves
    steps out only when more than 0.1 s behind); or longer gaps that add up to more than the time
    the node counted as skipped meanwhile (`skipped_s`: the growth of `skipped_steps` x step over
    the stamps' window, from /diagnostics). After such a stall the node re-bases its pace at that
    tick, so a gap exceeds the skipped steps by less than one step (plus 0.1 ms of following the
    system clock; docs/ros_node.md). On a machine that keeps up every gap is one period, exactly."""
    gaps = [b - a for a, b in zip(stamps_s, stamps_s[1:])]
    odd = [g for g in gaps if g < period_s - 1e-6]
    long = [g for g in gaps if g > period_s + 1e-6]
    odd += [g for g in long if g - period_s < 0.1 - step_s]
    if sum(g - period_s for g in long) > skipped_s + len(long) * (step_s + 1e-4) + 1e-6:
        odd += long
    return odd


def loop_values(array):
    """The key-values of the plant loop's status in one DiagnosticArray ({} if it has none)."""
    for s in array.status:
        if s.name.endswith("plant loop"):
            return {v.key: v.value for v in s.values}
    return {}


def skipped_s(diagnostics, k):
    """Steps the node counted as skipped by its k-th /diagnostics in a Collector, as time (1 ms steps)."""
    return int(loop_values(diagnostics.msgs[k])["skipped_steps"]) * 1e-3


def loop_status(diagnostics):
    """The key-values of the newest /diagnostics status of the plant loop in a Collector."""
    for arr in reversed(diagnostics.msgs):
        if loop_values(arr):
            return loop_values(arr)
    return {}


def counted(probe, diagnostics, key, at_least):
    """Wait until /diagnostics counts `at_least` of `key` (or the count stands still for STALL_S);
    the last value seen."""
    value = lambda: int(loop_status(diagnostics).get(key, "0"))
    spin_until(probe, lambda: value() >= at_least, value)
    return value()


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

    def hold(self, front, rear=None, states=1):
        """Publish (front, rear) at 50 Hz until `states` States in a row show it applied."""
        def applied():
            got = self.states.msgs[-states:]
            return len(got) == states and all(m.front_road_z == front and (rear is None or m.rear_road_z == rear)
                                              for m in got)
        n0 = len(self.states.msgs)
        assert publish_until(self.probe, self.pub, lambda: self.sample(front, rear), applied, lambda: len(self.states.msgs),
                             lambda: len(self.states.msgs) > n0 + states + 1000), f"the road {front} did not apply within 1000 States"

    def shows(self, front, within=1000):
        """Spin until the newest State rides on `front`; False if `within` more States came first."""
        s, n0 = self.states.msgs, len(self.states.msgs)
        return spin_until(self.probe, lambda: s and s[-1].front_road_z == front, lambda: len(s),
                          lambda: len(s) > n0 + within)

    def advance(self, sim_s):
        """The States received while the plant advanced `sim_s` of simulated time (stamps)."""
        s, n0 = self.states.msgs, len(self.states.msgs)
        span = lambda: stamp_s(s[-1].header.stamp) - stamp_s(s[n0].header.stamp) if len(s) > n0 else 0.0
        assert spin_until(self.probe, lambda: span() >= sim_s, lambda: len(s)), \
            f"the States stopped after {span():.3f} of {sim_s} simulated s"
        return s[n0:]

    def counted(self, key, at_least):
        return counted(self.probe, self.diagnostics, key, at_least)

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
