"""Benchmark of half_car_node (run it through launch_scripts/bench_node.sh, inside the netns).

Prints, all measured in the same run:
  1. loop timing at 1 kHz over BENCH_SECONDS (default 60) next to the bare pacer loop
     (bench_sleep_floor) running at the same time: lateness p50/p99, >1 ms fraction,
     overruns, drift, CPU % of one core (rusage of the node process);
  2. latency: road sample published -> first state carrying it (publish_rate_hz = rate_hz),
     against the round trip of an rclpy echo node (separate process), and of an echo on
     ros2-client (bench_dds_echo: the transport's floor), p50/p99;
  3. sim time with real_time_factor 0: simulated seconds per wall second, failed writes, and
     with rclpy subscribed the States it received of those published (nothing is to be lost);
  4. time from SIGTERM until the node is gone from the graph;
  5. lockstep periods per second with an rclpy controller vs 1 / rclpy echo round trip
     (bench_lockstep.py).
"""

import json
import tempfile
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release"


def echo_main():
    import rclpy
    from half_car_msgs.msg import RoadProfile
    from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
    rclpy.init()
    n = rclpy.create_node("bench_echo")
    q = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10)
    pub = n.create_publisher(RoadProfile, "/bench/echo_out", q)
    n.create_subscription(RoadProfile, "/bench/echo_in", pub.publish, q)
    rclpy.spin(n)  # ended by the bench with SIGKILL (a helper: no clean-up needed)


def pct(xs, q):
    xs = sorted(xs)
    if not xs:
        return float("nan")
    return xs[min(len(xs) - 1, max(0, int(q * len(xs) + 0.999999) - 1))]


def summary_of(stderr_text):
    for line in stderr_text.splitlines():
        if line.startswith("half_car_node summary: "):
            return json.loads(line.split(": ", 1)[1])
    raise RuntimeError("no summary from the node:\n" + stderr_text[-2000:])


def recorded_line(stderr_text):
    """'N messages, D dropped (queue full)' from the node's last recorder line."""
    lines = [l.split(": ", 2)[-1] for l in stderr_text.splitlines() if "]: recorded " in l]
    return lines[-1].split(": ", 1)[-1] if lines else "no recorder line"


def run_node(args, log):
    # The node records (record.enabled defaults to true): into the temp folder, not the repo.
    rec = f"record.path:={Path(log).with_suffix('.mcap')}"
    return subprocess.Popen([str(BIN / "half_car_node"), "--ros-args", "-p", "status_period_s:=0.0", "-p", rec, *args],
                            stdout=subprocess.DEVNULL, stderr=open(log, "w"))


def main():
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
    from half_car_msgs.msg import Metrics, State, RoadProfile
    from std_msgs.msg import Header

    secs = float(os.environ.get("BENCH_SECONDS", "60"))
    lat_secs = float(os.environ.get("BENCH_LATENCY_SECONDS", "20"))
    # A folder of its own: the node never overwrites a recording, and runs of the bench in other
    # namespaces may share /tmp.
    tmp = Path(tempfile.mkdtemp(prefix="bench_node_"))
    rclpy.init()
    probe = rclpy.create_node("bench_probe")
    q = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10)

    def spin(seconds, until=None):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(probe, timeout_sec=0.005)
            if until and until():
                return True
        return False

    def on_graph(fqn):
        return any((ns.rstrip("/") + "/" + n) == fqn for n, ns in probe.get_node_names_and_namespaces())

    out = {}
    # 1. Loop timing: node and floor side by side.
    print(f"== 1. loop timing, 1 kHz, {secs:.0f} s: node and bare pacer loop in the same run", flush=True)
    floor = subprocess.Popen([str(BIN / "bench_sleep_floor"), "1000", str(secs)], stdout=subprocess.PIPE, text=True)
    node = run_node(["-p", f"stop_after_s:={secs}"], tmp / "bench_timing.log")
    got = []
    sub = probe.create_subscription(Metrics, "/half_car/metrics", lambda m: got.append(1), q)
    cpu, floor_cpu = None, None
    while cpu is None or floor_cpu is None:
        spin(0.5)
        # Reap both ourselves to get their rusage (CPU time of all threads).
        if cpu is None:
            pid, status, ru = os.wait4(node.pid, os.WNOHANG)
            if pid:
                cpu = ru.ru_utime + ru.ru_stime
                node.returncode = os.waitstatus_to_exitcode(status)
        if floor_cpu is None:
            pid, status, ru = os.wait4(floor.pid, os.WNOHANG)
            if pid:
                floor_cpu = ru.ru_utime + ru.ru_stime
                floor.returncode = os.waitstatus_to_exitcode(status)
    probe.destroy_subscription(sub)
    fl = json.loads(floor.stdout.read())
    fl["cpu_percent_of_core"] = 100.0 * floor_cpu / secs
    nd = summary_of((tmp / "bench_timing.log").read_text())
    nd["cpu_percent_of_core"] = 100.0 * cpu / nd["wall_time_s"]
    nd["metrics_received_by_probe"] = len(got)
    out["timing"] = {"node": nd, "floor": fl}
    fmt = lambda x: f"{x * 1e3:8.3f} ms"
    print(f"{'':24}{'node':>12}{'floor':>12}")
    for k in ("lateness_p50_s", "lateness_p99_s", "lateness_max_s"):
        print(f"{k:24}{fmt(nd[k])}{fmt(fl[k])}")
    print(f"{'late > 1 ms':24}{nd['late_over_1ms_fraction'] * 100:10.3f} %{fl['late_over_1ms_fraction'] * 100:10.3f} %")
    print(f"{'overruns':24}{nd['overruns']:12d}{fl['overruns']:12d}")
    print(f"{'drift (sim - wall)':24}{fmt(nd['drift_s'])}{fmt(fl['drift_s'])}")
    print(f"ratio node/floor: p50 {nd['lateness_p50_s'] / max(fl['lateness_p50_s'], 1e-9):.2f}, "
          f"p99 {nd['lateness_p99_s'] / max(fl['lateness_p99_s'], 1e-9):.2f}; steps {nd['steps']} in "
          f"{nd['wall_time_s']:.3f} s wall; node CPU {nd['cpu_percent_of_core']:.2f} % of a core "
          f"(the bare 1 kHz floor loop alone {fl['cpu_percent_of_core']:.2f} %); "
          f"metrics received {len(got)}", flush=True)

    # 2. Latency: road -> state vs an rclpy echo round trip (the bar), and vs an echo written on
    # ros2-client like the node (the transport's own floor). The three are sent in turn, in a
    # rotating order, so none always goes first.
    print(f"== 2. latency over {lat_secs:.0f} s: road sample -> state (publish_rate_hz = rate_hz = 1000) "
          "vs rclpy echo round trip vs ros2-client echo round trip", flush=True)
    echo = subprocess.Popen([sys.executable, __file__, "echo"])
    rs_echo = subprocess.Popen([str(BIN / "bench_dds_echo")], stderr=subprocess.DEVNULL)
    node = run_node(["-p", "road.source:=topic", "-p", "publish_rate_hz:=1000.0"], tmp / "bench_latency.log")
    paths = {
        "road -> state": (probe.create_publisher(RoadProfile, "/half_car/road", q), State, "/half_car/state", "front_road_z"),
        "rclpy echo RTT": (probe.create_publisher(RoadProfile, "/bench/echo_in", q), RoadProfile, "/bench/echo_out", "front"),
        "ros2-client echo RTT": (probe.create_publisher(RoadProfile, "/bench/rs_echo_in", q), RoadProfile, "/bench/rs_echo_out", "front"),
    }
    sent = {k: {} for k in paths}
    got = {k: [] for k in paths}

    # The probe takes all three as raw CDR and reads the one float it needs at its fixed offset:
    # the 1 kHz state stream would otherwise keep the probe's Python busy deserializing, and that
    # queueing would be charged to the node. Same treatment for the two echoes.
    import struct
    from rclpy.serialization import serialize_message
    marker = 12345.678125

    def offset_of(ty, field, **strings):
        # Strings before the field shift it: the template carries the ones the sender sends.
        m = ty(**strings)
        setattr(m, field, marker)
        return serialize_message(m).index(struct.pack("<d", marker))

    strings = {"road -> state": {"header": Header(frame_id="base_link"), "absorber": "ides"},  # the node's defaults
               "rclpy echo RTT": {"header": Header(frame_id="road")},
               "ros2-client echo RTT": {"header": Header(frame_id="road")}}

    def receiver(key, ty, field):
        off = offset_of(ty, field, **strings[key])

        def cb(raw):
            t = sent[key].pop(struct.unpack_from("<d", raw, off)[0], None)
            if t is not None:
                got[key].append(time.monotonic() - t)
        return cb

    subs = [probe.create_subscription(ty, topic, receiver(k, ty, field), q, raw=True) for k, (_, ty, topic, field) in paths.items()]
    ok = spin(20.0, lambda: all(p.get_subscription_count() > 0 for p, *_ in paths.values())
              and all(probe.count_publishers(topic) > 0 for _, _, topic, _ in paths.values()))
    assert ok, "latency set-up: node or echoes not matched"
    spin(1.0)
    k = 0
    keys = list(paths)
    end = time.monotonic() + lat_secs
    while time.monotonic() < end:
        k += 1
        v = 1e-6 * k  # unique value identifies the sample
        h = Header(stamp=probe.get_clock().now().to_msg(), frame_id="road")
        for i in range(len(keys)):
            key = keys[(k + i) % len(keys)]
            sent[key][v] = time.monotonic()
            paths[key][0].publish(RoadProfile(header=h, front=v, rear=v, has_rear=True))
        spin(0.01)
    spin(0.5)
    for s in subs:
        probe.destroy_subscription(s)
    node.send_signal(signal.SIGTERM)
    node.wait()
    for p in (echo, rs_echo):
        p.kill()
        p.wait()
    out["latency"] = {key: {"n": len(xs), "sent": k, "p50_s": pct(xs, 0.5), "p99_s": pct(xs, 0.99), "max_s": max(xs, default=float("nan"))}
                      for key, xs in got.items()}
    for name, xs in got.items():
        print(f"{name:22} n={len(xs):5d}/{k}  p50 {fmt(pct(xs, 0.5))}  p99 {fmt(pct(xs, 0.99))}  max {fmt(max(xs, default=float('nan')))}")
    lat, rtt, rs = got["road -> state"], got["rclpy echo RTT"], got["ros2-client echo RTT"]
    print(f"p99 ratio (road->state)/(rclpy echo RTT): {pct(lat, 0.99) / pct(rtt, 0.99):.2f}; "
          f"p50 ratio {pct(lat, 0.5) / pct(rtt, 0.5):.2f}; "
          f"node over the ros2-client echo: p50 {1e3 * (pct(lat, 0.5) - pct(rs, 0.5)):+.3f} ms, "
          f"p99 {1e3 * (pct(lat, 0.99) - pct(rs, 0.99)):+.3f} ms", flush=True)

    def lifecycle(label):
        from lifecycle_msgs.srv import ChangeState
        client = probe.create_client(ChangeState, "/half_car/change_state")
        assert client.wait_for_service(timeout_sec=20.0), "no /half_car/change_state"
        req = ChangeState.Request()
        req.transition.label = label
        fut = client.call_async(req)
        rclpy.spin_until_future_complete(probe, fut, timeout_sec=20.0)
        assert fut.done() and fut.result().success, f"lifecycle {label} refused"
        probe.destroy_client(client)

    # 3. Sim time as fast as possible.
    print("== 3. sim time, real_time_factor 0, 600 simulated s (20 s with rclpy subscribed)", flush=True)
    for label, with_sub in (("no subscriber", False), ("metrics+state+clock subscribed by rclpy", True)):
        subs, states = [], []
        if with_sub:
            from rosgraph_msgs.msg import Clock
            subs = [probe.create_subscription(Metrics, "/half_car/metrics", lambda m: None, q),
                    probe.create_subscription(State, "/half_car/state", lambda m: states.append(1), q),
                    probe.create_subscription(Clock, "/clock", lambda m: None, q)]
        # Each run records to a file of its own (a recording is never overwritten).
        log = tmp / f"bench_fast_{'sub' if with_sub else 'nosub'}.log"
        # Managed, activated once the probe's readers are matched: as fast as possible the run
        # would otherwise be over before discovery (nothing written: nobody listened).
        # (Without subscribers unmanaged: the loop's wall time would include the wait.)
        managed = ["-p", "lifecycle:=true"] if with_sub else []
        # Lossless, the plant runs only as fast as rclpy takes the messages (a few hundred per
        # second here): 20 simulated s with the subscriber.
        sim_s = 20.0 if with_sub else 600.0
        node = run_node([*managed, "-p", "use_sim_time:=true", "-p", "real_time_factor:=0.0", "-p", f"stop_after_s:={sim_s}"], log)
        if with_sub:
            assert spin(20.0, lambda: on_graph("/half_car")), "node did not appear"
            lifecycle("configure")
            assert spin(20.0, lambda: subs[1].get_publisher_count() > 0), "State writer not matched"
            spin(1.0)  # and the node's graph watcher sees the probe's readers
            lifecycle("activate")
        t_active = time.monotonic()
        while node.poll() is None:
            spin(0.05)
        wall_active = time.monotonic() - t_active
        spin(0.5)  # what is still in flight
        for s in subs:
            probe.destroy_subscription(s)
        fs = summary_of(log.read_text())
        # 100 Hz publishing (the default), from t = 0.01 s.
        fs["states_received"], fs["states_published"] = len(states), round(fs["sim_time_s"] * 100)
        out.setdefault("sim_time_fast", {})[label] = fs
        if with_sub:
            # From activation to exit as the probe saw it (the loop's own clock ran while inactive).
            fs["wall_time_s"], fs["real_time_factor"] = wall_active, fs["sim_time_s"] / wall_active
        print(f"{label:42}: {fs['sim_time_s']:.1f} s simulated in {fs['wall_time_s']:.3f} s wall = "
              f"{fs['real_time_factor']:.0f}x real time, {fs['publish_errors']} failed writes, "
              + (f"{len(states)} of {fs['states_published']} States received (keep-last 10), " if with_sub else "") +
              f"recorder: {recorded_line(log.read_text())}", flush=True)

    # 4. Leaving the graph.
    print("== 4. SIGTERM -> gone from the graph (seen by an rclpy probe)", flush=True)
    times = []
    for i in range(3):
        node = run_node([], tmp / f"bench_leave_{i}.log")
        assert spin(20.0, lambda: on_graph("/half_car")), "node did not appear"
        spin(1.0)
        t0 = time.monotonic()
        node.send_signal(signal.SIGTERM)
        gone = spin(30.0, lambda: not on_graph("/half_car"))
        dt = time.monotonic() - t0
        node.wait()
        times.append(dt if gone else float("inf"))
        print(f"run {i + 1}: exit code {node.returncode}, gone after {dt:.3f} s", flush=True)
    out["leave_graph_s"] = times
    sys.path.insert(0, str(Path(__file__).parent))
    import bench_lockstep
    bench_lockstep.run(probe, out, tmp)
    print("== JSON")
    print(json.dumps(out))
    shutil.rmtree(tmp, ignore_errors=True)
    probe.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    if sys.argv[1:] == ["echo"]:
        echo_main()
    else:
        main()
