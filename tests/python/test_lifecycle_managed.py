"""The managed node (lifecycle:=true) through rclpy clients of the lifecycle_msgs services.

(test_node_lifecycle.py is about the process: signals, exit codes, leaving the graph.)
"""

import time

from conftest import call, spin_for, wait_until
from _recording import mcap_messages


def _state(ros):
    from lifecycle_msgs.srv import GetState
    return call(ros, GetState, "/half_car/get_state", GetState.Request()).current_state.label


def _change(ros, label):
    from lifecycle_msgs.srv import ChangeState
    req = ChangeState.Request()
    req.transition.label = label
    return call(ros, ChangeState, "/half_car/change_state", req).success


def _available(ros):
    from lifecycle_msgs.srv import GetAvailableTransitions
    r = call(ros, GetAvailableTransitions, "/half_car/get_available_transitions", GetAvailableTransitions.Request())
    return [d.transition.label for d in r.available_transitions]


def _quiet(ros, collectors, seconds=1.3):
    """Nothing on any of `collectors` written after now, over `seconds` of spinning. Judged by
    when the node wrote it (the DDS source timestamp, system clock), not by arrival: on a busy
    machine what was sent before a transition may arrive well after it. (Not by header stamps:
    while the plant stands still they stay at its simulated time.)"""
    since_ns = time.time_ns()
    spin_for(ros, seconds)
    return not [t for c in collectors for t in c.sent_ns if t > since_ns]


def test_transitions_and_nothing_published_unless_active(ros, start_node, collect, tmp_path):
    from half_car_msgs.msg import State
    from diagnostic_msgs.msg import DiagnosticArray
    from lifecycle_msgs.msg import TransitionEvent
    from lifecycle_msgs.srv import GetAvailableStates, GetAvailableTransitions
    from half_car_msgs.srv import Step
    node = start_node("-p", "lifecycle:=true")
    states = collect(State, "/half_car/state")
    diags = collect(DiagnosticArray, "/diagnostics")
    events = collect(TransitionEvent, "/half_car/transition_event")
    rec = tmp_path / "node0.mcap"  # record.path of the start_node fixture

    assert _state(ros) == "unconfigured"
    assert _available(ros) == ["configure", "shutdown"]
    labels = {s.label for s in call(ros, GetAvailableStates, "/half_car/get_available_states", GetAvailableStates.Request()).available_states}
    assert {"unconfigured", "inactive", "active", "finalized", "configuring", "activating"} <= labels
    # Of type GetAvailableTransitions, as rcl_lifecycle serves it.
    graph = call(ros, GetAvailableTransitions, "/half_car/get_transition_graph", GetAvailableTransitions.Request()).available_transitions
    assert len(graph) == 25 and any(d.transition.label == "activate" and d.goal_state.label == "activating" for d in graph)
    assert not _change(ros, "activate"), "activate from unconfigured must be refused"
    assert _quiet(ros, [states, diags]) and not states.msgs and not diags.msgs, "published while unconfigured"
    assert not rec.exists(), "the recording opens at configure"

    assert _change(ros, "configure") and _state(ros) == "inactive"
    assert rec.exists(), "configure opens the recording"
    assert ros.count_publishers("/half_car/state") >= 1, "inactive: the publishers exist"
    assert _quiet(ros, [states, diags]) and not states.msgs, "published while inactive"
    r = call(ros, Step, "/half_car/step", Step.Request(periods=1))
    assert not r.success and "inactive" in r.message, r.message

    assert _change(ros, "activate") and _state(ros) == "active"
    assert states.wait(20), "nothing published while active"
    assert _change(ros, "deactivate") and _state(ros) == "inactive"
    assert _quiet(ros, [states, diags]), "published after deactivate"
    t_kept = max(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in states.msgs)
    # Activated again, the plant goes on from where it was (its state was kept).
    n = len(states.msgs)
    assert _change(ros, "activate") and states.wait(n + 5)
    assert states.msgs[n].header.stamp.sec + states.msgs[n].header.stamp.nanosec * 1e-9 >= t_kept
    assert _change(ros, "deactivate")

    assert _change(ros, "cleanup") and _state(ros) == "unconfigured"
    # Cleanup finished the recording: it reads back whole (summary, CRCs) and holds the states.
    recorded = [m for m in mcap_messages(rec) if m[0] == "/half_car/state"]
    assert len(recorded) >= 20
    assert _change(ros, "shutdown") and _state(ros) == "finalized"
    assert _available(ros) == []

    want = [("unconfigured", "configuring"), ("configuring", "inactive"), ("inactive", "activating"), ("activating", "active"),
            ("active", "deactivating"), ("deactivating", "inactive"), ("inactive", "activating"), ("activating", "active"),
            ("active", "deactivating"), ("deactivating", "inactive"), ("inactive", "cleaningup"), ("cleaningup", "unconfigured"),
            ("unconfigured", "shuttingdown"), ("shuttingdown", "finalized")]
    assert events.wait(len(want)), f"{len(events.msgs)} of {len(want)} transition events"
    spin_for(ros, 0.3)   # (one too many would show here)
    got = [(e.start_state.label, e.goal_state.label) for e in events.msgs]
    assert got == want
    assert node.terminate() == 0, node.log()


def test_configure_fails_with_the_reason_and_stays_unconfigured(ros, start_node, tmp_path):
    # A recording path that exists already cannot be opened (never overwritten): configure fails.
    taken = tmp_path / "taken.mcap"
    taken.write_bytes(b"not mine")
    node = start_node("-p", "lifecycle:=true", "-p", f"record.path:={taken}")
    assert not _change(ros, "configure")
    assert _state(ros) == "unconfigured"
    # The log line comes through the node's log channel: waited for, while the log grows.
    assert wait_until(lambda: "configure failed" in node.log(), lambda: len(node.log())), node.log()
    assert "taken.mcap" in node.log(), node.log()
    assert taken.read_bytes() == b"not mine"
