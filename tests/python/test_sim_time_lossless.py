"""Sim time as fast as possible (real_time_factor 0) loses nothing: a reliable rclpy subscriber
of the State gets every one, and the node reports no failed write (issue 15).

The node runs managed (lifecycle:=true) so that it takes its first step only once the
subscriber is matched: as fast as possible, the steps of the first discovery round trip would
otherwise go out before anyone listened (skipped, not failed: no reader, no write).
"""

import json

from conftest import call, spin_until, stamp_s

SIM_S = 20.0
PUBLISH_HZ = 100.0  # the default publish_rate_hz


def _change(ros, label):
    from lifecycle_msgs.srv import ChangeState
    req = ChangeState.Request()
    req.transition.label = label
    return call(ros, ChangeState, "/half_car/change_state", req).success


def _state(ros):
    from lifecycle_msgs.srv import GetState
    return call(ros, GetState, "/half_car/get_state", GetState.Request()).current_state.label


def _summary(log):
    lines = [l for l in log.splitlines() if l.startswith("half_car_node summary: ")]
    assert lines, f"no summary from the node:\n{log[-2000:]}"
    return json.loads(lines[-1].split(": ", 1)[1])


def test_every_state_arrives_at_real_time_factor_0(ros, start_node, tmp_path):
    from half_car_msgs.msg import State
    from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
    node = start_node("-p", "lifecycle:=true", "-p", "use_sim_time:=true", "-p", "real_time_factor:=0.0",
                      "-p", f"stop_after_s:={SIM_S}")
    # Reliable, and keep-all: a keep-last reader drops its own oldest samples when its
    # callbacks fall behind, whatever the writer does (DDS reader history, not the wire).
    stamps = []
    sub = ros.create_subscription(State, "/half_car/state", lambda m: stamps.append(m.header.stamp),
                                  QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL))
    try:
        assert _change(ros, "configure")
        # Matched both ways before the first step. The probe sees the node's writer. The node has
        # seen the probe's reader once it answers a service call made after the reader was
        # made: its reply waits until the node matched the client's reply reader, and the
        # probe announces its readers in order on one reliable discovery writer, the State
        # reader first. (No wall-clock pause: a busy machine may take longer than any.)
        assert spin_until(ros, lambda: sub.get_publisher_count() > 0), "the State writer never matched"
        assert _state(ros) == "inactive"
        assert _change(ros, "activate")
        expected = round(SIM_S * PUBLISH_HZ)
        spin_until(ros, lambda: len(stamps) >= expected or node.proc.poll() is not None, lambda: len(stamps))
        assert node.wait(stop_after_s=SIM_S) == 0, node.log()
        # Anything still in flight (the node's writers linger to repair what a reader missed).
        spin_until(ros, lambda: len(stamps) >= expected, lambda: len(stamps), stall_s=5.0)
    finally:
        ros.destroy_subscription(sub)
    summary = _summary(node.log())
    assert summary["sim_time_s"] >= SIM_S - 1e-9, summary
    assert summary["publish_errors"] == 0, f"failed writes: {summary}"
    ts = [round(stamp_s(s) * PUBLISH_HZ) for s in stamps]
    assert len(ts) == expected, f"{len(ts)} of {expected} States arrived (first {ts[:3]}, last {ts[-3:]})"
    missing = sorted(set(range(1, expected + 1)) - set(ts))
    assert not missing, f"{len(missing)} stamps missing, first {[k / PUBLISH_HZ for k in missing[:5]]} s"
    assert ts == list(range(1, expected + 1)), "States out of order or repeated"
