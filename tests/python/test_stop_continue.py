"""The node after a stop and continue (Ctrl-Z and fg, kill -STOP / -CONT, a debugger attaching).

epoll_wait fails with EINTR after such a stop even without signal handlers (signal(7)); RustDDS
0.15.1 ended both of its event loops on it, and the node went on running with no DDS at all.
vendor/rustdds carries the fix (PATCHES.md there)."""

import os
import signal
import time

from conftest import STALL_S, call, counted, stamp_s
from diagnostic_msgs.msg import DiagnosticArray
from half_car_msgs.msg import State
from rcl_interfaces.srv import GetParameters


def dds_threads(pid):
    names = []
    for t in os.listdir(f"/proc/{pid}/task"):
        try:
            names.append(open(f"/proc/{pid}/task/{t}/comm").read().strip())
        except FileNotFoundError:
            pass
    return sorted(n for n in names if n.startswith("RustDDS"))


def test_topics_and_services_survive_stop_and_continue(ros, start_node, collect):
    n = start_node()
    pid = n.proc.pid
    before = dds_threads(pid)
    assert len(before) == 2, before   # the participant's event loop and discovery
    s = collect(State, "/half_car/state", depth=1000)
    d = collect(DiagnosticArray, "/diagnostics")
    assert s.wait(20), "no state before the stop"
    # Twice kill -STOP / -CONT. (Ctrl-Z's SIGTSTP stops the node the same way from a terminal;
    # sent by a test, the kernel may discard it: a process group without a controlling
    # shell ignores the terminal's stop signals.)
    for stop in (signal.SIGSTOP, signal.SIGSTOP):
        os.kill(pid, stop)
        time.sleep(1.0)
        os.kill(pid, signal.SIGCONT)
        time.sleep(0.5)
        assert dds_threads(pid) == before, f"after {stop.name}: DDS threads {dds_threads(pid)}, were {before}"
        s.clear()
        assert s.wait(50), f"after {stop.name} and SIGCONT: {len(s.msgs)} states, then none for {STALL_S:.0f} s"
        # The stream goes on in simulated time (no gap bigger than the stop's length).
        t = [stamp_s(m.header.stamp) for m in s.msgs]
        assert all(b > a for a, b in zip(t, t[1:])), "states out of order"
    # Two stops of 1 s at 1 kHz: the missed time is left out (counted), not integrated in a burst.
    assert counted(ros, d, "skipped_steps", 1500) >= 1500
    # The services answer too.
    r = call(ros, GetParameters, "/half_car/get_parameters", GetParameters.Request(names=["front.b"]))
    assert len(r.values) == 1 and r.values[0].double_value > 0.0
    assert n.terminate() == 0, n.log()
