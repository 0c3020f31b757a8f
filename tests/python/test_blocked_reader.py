"""A reliable reader that stops taking samples (docs/ros_node.md, "Blocked readers"): a lossless
run (sim time as fast as possible: every write waits for room) is held by it, says so on
/diagnostics while it waits, naming the topic, and after blocked_reader.timeout_s goes on without
it (counting what was not sent) or stops with an error, its recording whole.

The stalled reader is a real subscriber process stopped with SIGSTOP, as a user's
`ros2 topic echo` suspended with Ctrl-Z is."""

import os
import select
import signal
import subprocess
import sys
import time

from conftest import loop_values, spin_until, wait_exit
from diagnostic_msgs.msg import DiagnosticArray

READER = """
import sys, rclpy
from rclpy.node import Node
from half_car_msgs.msg import State
rclpy.init()
n = Node("stalled_reader")
got = [0]
def cb(m):
    got[0] += 1
    if got[0] == 1:
        print("ready", flush=True)
n.create_subscription(State, sys.argv[1], cb, 10)
rclpy.spin(n)
"""

FAST = ["-p", "use_sim_time:=true", "-p", "real_time_factor:=0.0", "-p", "publish_rate_hz:=100.0"]


def start_reader(topic):
    r = subprocess.Popen([sys.executable, "-c", READER, topic], stdout=subprocess.PIPE, text=True)
    ready, _, _ = select.select([r.stdout], [], [], 60.0)
    assert ready and r.stdout.readline().strip() == "ready", "the reader got no State"
    return r


def end(reader):
    for sig in (signal.SIGCONT, signal.SIGKILL):
        try:
            os.kill(reader.pid, sig)
        except ProcessLookupError:
            pass
    reader.wait()


def blocked_report(diag, topic):
    """The first /diagnostics that reports a write waiting on `topic`, if any."""
    for a in diag.msgs:
        v = loop_values(a)
        if topic in v.get("blocked_write", ""):
            return a
    return None


def test_a_stopped_reader_is_reported_then_the_plant_goes_on_then_it_reads_again(ros, start_node, collect):
    node = start_node(*FAST, "-p", "blocked_reader.timeout_s:=2.0", "-p", "record.enabled:=false")
    diag = collect(DiagnosticArray, "/diagnostics", depth=1000)
    reader = start_reader("/half_car/state")
    try:
        os.kill(reader.pid, signal.SIGSTOP)
        stopped = time.monotonic()
        assert spin_until(ros, lambda: blocked_report(diag, "/half_car/state"), lambda: len(diag.msgs)), \
            f"no /diagnostics report of the blocked write:\n{said(node)}"
        reported_s = time.monotonic() - stopped
        a = blocked_report(diag, "/half_car/state")
        st = a.status[0]
        assert st.level in (1, b"\x01"), st.level
        assert "/half_car/state" in st.message and "blocked_reader.timeout_s = 2" in st.message, st.message
        # After the timeout the plant goes on: simulated time moves while the reader is still
        # stopped, and what it did not get is counted.
        def values():
            return loop_values(diag.msgs[-1]) if diag.msgs else {}

        def sim_time():
            return float(values().get("sim_time_s", "0"))
        assert spin_until(ros, lambda: int(values().get("blocked_reader_missed", "0")) > 0, lambda: len(diag.msgs)), \
            said(node)
        assert values()["blocked_topics"] == "/half_car/state", values()
        t_given_up = sim_time()
        assert spin_until(ros, lambda: sim_time() > t_given_up + 5.0, sim_time), "the plant did not go on"
        assert "goes on without waiting for it" in node.log()
        assert diag.msgs[-1].status[0].level in (1, b"\x01")
        print(f"\nblocked write reported {reported_s:.2f} s after SIGSTOP (the bar: within 1 s)")
        # The reader reads again: the writer writes to it again, and says so.
        os.kill(reader.pid, signal.SIGCONT)
        t_continued = sim_time()
        assert spin_until(ros, lambda: "take samples again" in node.log() and values().get("blocked_topics") == "",
                          give_up=lambda: sim_time() > t_continued + 100.0), said(node)
        # A sample given up is counted once: as blocked_reader_missed, not as a publish error.
        assert values()["publish_errors"] == "0", values()
    finally:
        end(reader)


def said(node):
    """The node's log without its status lines."""
    return "\n".join(line for line in node.log().splitlines() if "real-time factor" not in line)[-3000:]


def test_on_timeout_stop_ends_the_node_with_an_error_and_a_whole_recording(ros, start_node, tmp_path):
    from _recording import mcap_messages
    node = start_node(*FAST, "-p", "blocked_reader.timeout_s:=1.0", "-p", "blocked_reader.on_timeout:=stop")
    reader = start_reader("/half_car/state")
    try:
        os.kill(reader.pid, signal.SIGSTOP)
        code = wait_exit(node.proc, lambda: len(node.log()))
        assert code == 1, (code, node.log()[-3000:])
        log = node.log()
        assert "the node stops (blocked_reader.on_timeout stop)" in log and "/half_car/state" in log, log[-3000:]
        # On its way out no write waits again for the stalled reader.
        after = log[log.index("the node stops (blocked_reader.on_timeout stop)"):]
        assert "has waited" not in after, said(node)
        msgs = mcap_messages(tmp_path / "node0.mcap")
        assert any(t == "/half_car/state" for t, *_ in msgs)
    finally:
        end(reader)
