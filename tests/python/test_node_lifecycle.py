"""Start and shutdown: the node restarts itself once with glibc's thread caches off; SIGTERM/SIGINT
stop the loop, the node leaves the graph at once, exit code 0."""

import os
import signal
import time

from conftest import node_names, spin_until


def _leave(ros, start_node, sig):
    n = start_node()
    t0 = time.monotonic()
    n.proc.send_signal(sig)
    assert n.wait(running=False) == 0, n.log()
    # Without dropping the node it would linger ~50 s (DDS lease); the bench measures the
    # exact time, this checks it is gone well before the lease could expire.
    gone = spin_until(ros, lambda: "/half_car" not in node_names(ros), stall_s=30.0)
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


def _tunables(pid):
    """GLIBC_TUNABLES as the node was started with it. glibc's loader parses the value in place,
    writing a NUL at each ':', so the tunables after the first read as entries of their own."""
    env = open(f"/proc/{pid}/environ", "rb").read().decode().split("\0")
    for i, kv in enumerate(env):
        if kv.startswith("GLIBC_TUNABLES="):
            parts = [kv.split("=", 1)[1]]
            for e in env[i + 1:]:
                if not e.startswith("glibc."):
                    break
                parts.append(e)
            return ":".join(parts)
    return None


def test_node_runs_with_glibc_thread_caches_off_unless_told_otherwise(ros, start_node):
    # The same PID, re-executed with the tunable (src/heap.rs: why, and what it measured).
    plain = {k: v for k, v in os.environ.items() if k != "GLIBC_TUNABLES"}
    n = start_node(env=plain)
    assert _tunables(n.proc.pid) == "glibc.malloc.tcache_count=0", n.log()
    assert n.terminate() == 0, n.log()
    # Other tunables are kept; a tcache count of the user's own is left as it is.
    # (Each under its own name: the graph may still list the one before for a moment.)
    n = start_node("-r", "__node:=half_car_b", fqn="/half_car_b", env=dict(plain, GLIBC_TUNABLES="glibc.malloc.arena_max=4"))
    assert _tunables(n.proc.pid) == "glibc.malloc.arena_max=4:glibc.malloc.tcache_count=0", n.log()
    assert n.terminate() == 0, n.log()
    n = start_node("-r", "__node:=half_car_c", fqn="/half_car_c", env=dict(plain, GLIBC_TUNABLES="glibc.malloc.tcache_count=7"))
    assert _tunables(n.proc.pid) == "glibc.malloc.tcache_count=7", n.log()
    assert n.terminate() == 0, n.log()
