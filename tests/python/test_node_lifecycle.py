"""Shutdown: SIGTERM/SIGINT stop the loop, the node leaves the graph at once, exit code 0."""

import signal
import time

from conftest import node_names, spin_for


def _leave(ros, start_node, sig):
    n = start_node()
    t0 = time.monotonic()
    n.proc.send_signal(sig)
    assert n.proc.wait(timeout=10.0) == 0, n.log()
    # Without dropping the node it would linger ~50 s (DDS lease); the bench measures the
    # exact time, this checks it is gone well before the lease could expire.
    gone = spin_for(ros, 10.0, lambda: "/half_car" not in node_names(ros))
    assert gone, f"/half_car still on the graph {time.monotonic() - t0:.1f} s after the signal"
    assert "summary" in n.log()


def test_sigterm_leaves_graph_and_exits_0(ros, start_node):
    _leave(ros, start_node, signal.SIGTERM)


def test_sigint_leaves_graph_and_exits_0(ros, start_node):
    _leave(ros, start_node, signal.SIGINT)


def test_bad_command_line_is_refused_with_reason(ros, start_node, tmp_path):
    import subprocess
    from conftest import NODE_BIN
    for args, needle in [
        (["-p", "front.b:=-3.0"], "front.b"),
        (["-p", "absorber:=magic"], "magic"),
        (["--params-file", str(tmp_path / "missing.yaml")], "missing.yaml"),
        (["-p", "front.b=3"], "name:=value"),
    ]:
        r = subprocess.run([str(NODE_BIN), "--ros-args", *args], capture_output=True, text=True, timeout=20)
        assert r.returncode == 2 and needle in r.stderr, (args, r.returncode, r.stderr)
