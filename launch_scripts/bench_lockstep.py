"""Bench section: lockstep periods per second with an rclpy controller against the rclpy echo
round trip, measured in the same run (echo before, lockstep, echo after).

A lockstep period is one round trip: the node sends the State, the controller (an rclpy process,
tests/python/_skyhook.py) answers with a force, the node integrates. So the bar is 1 / RTT of an
rclpy echo measured the same way: ping-pong, the next ping sent as soon as the pong came.

Run inside the netns, from bench_node.py (section 5) or alone:
    tests/netns.sh .cache/venv/bin/python launch_scripts/bench_lockstep.py
BENCH_LOCKSTEP_PERIODS (default 5000) periods per lockstep run, as many pings per echo run.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release"
SKYHOOK = ROOT / "tests" / "python" / "_skyhook.py"


def ping_pong(probe, n):
    """n back-to-back round trips through the rclpy echo of bench_node.py; (pings per s, RTT p50 s)."""
    import rclpy
    from half_car_msgs.msg import RoadProfile
    from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
    q = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10)
    pub = probe.create_publisher(RoadProfile, "/bench/echo_in", q)
    back = []
    sub = probe.create_subscription(RoadProfile, "/bench/echo_out", lambda m: back.append(m.front), q)
    end = time.monotonic() + 20.0
    while (pub.get_subscription_count() == 0 or probe.count_publishers("/bench/echo_out") == 0) and time.monotonic() < end:
        rclpy.spin_once(probe, timeout_sec=0.05)
    # Warm up, then measure.
    rtts = []
    t_start = None
    for k in range(n + 50):
        if k == 50:
            t_start = time.monotonic()
        t0 = time.monotonic()
        pub.publish(RoadProfile(front=float(k)))
        deadline = t0 + 2.0
        while float(k) not in back and time.monotonic() < deadline:
            rclpy.spin_once(probe, timeout_sec=0.5)
        back.clear()
        if k >= 50:
            rtts.append(time.monotonic() - t0)
    wall = time.monotonic() - t_start
    probe.destroy_subscription(sub)
    probe.destroy_publisher(pub)
    rtts.sort()
    return n / wall, rtts[len(rtts) // 2]


def lockstep_run(periods, tmp):
    log = tmp / "bench_lockstep.log"
    node = subprocess.Popen([str(BIN / "half_car_node"), "--ros-args", "-p", "status_period_s:=0.0", "-p", "record.enabled:=false",
                             "-p", "sync.mode:=lockstep", "-p", f"stop_after_s:={periods * 0.001}"],
                            stdout=subprocess.DEVNULL, stderr=open(log, "w"))
    out = tmp / "bench_lockstep.json"
    subprocess.run([sys.executable, str(SKYHOOK), str(out), str(periods)], check=True, timeout=600)
    node.wait(timeout=60)
    summary = next(json.loads(l.split(": ", 1)[1]) for l in log.read_text().splitlines() if l.startswith("half_car_node summary: "))
    ctl = json.loads(out.read_text())
    return ctl["periods_per_s"], summary["lockstep"]


def run(probe, out, tmp):
    periods = int(os.environ.get("BENCH_LOCKSTEP_PERIODS", "5000"))
    print(f"== 5. lockstep, {periods} periods with an rclpy sky-hook controller vs rclpy echo ping-pong "
          f"({periods} round trips before and after)", flush=True)
    echo = subprocess.Popen([sys.executable, str(ROOT / "launch_scripts" / "bench_node.py"), "echo"])
    try:
        before, rtt_before = ping_pong(probe, periods)
        rate, ls = lockstep_run(periods, tmp)
        after, rtt_after = ping_pong(probe, periods)
    finally:
        echo.kill()
        echo.wait()
    bar = (before + after) / 2
    print(f"rclpy echo ping-pong: {before:.0f} and {after:.0f} round trips/s (RTT p50 {rtt_before * 1e3:.3f} / "
          f"{rtt_after * 1e3:.3f} ms)", flush=True)
    print(f"lockstep: {rate:.0f} periods/s seen by the controller, {ls['periods_per_s']:.0f} by the node "
          f"(wait for the force p50 {ls['wait_p50_s'] * 1e3:.3f} ms, p99 {ls['wait_p99_s'] * 1e3:.3f} ms; "
          f"stalls {ls['stalls']}, States sent again {ls['resends']})", flush=True)
    print(f"ratio 1/RTT over lockstep rate: {bar / rate:.2f} (goal <= 1.2)", flush=True)
    out["lockstep"] = {"periods": periods, "echo_round_trips_per_s": [before, after], "echo_rtt_p50_s": [rtt_before, rtt_after],
                       "controller_periods_per_s": rate, "node": ls, "ratio": bar / rate}


if __name__ == "__main__":
    import rclpy
    rclpy.init()
    probe = rclpy.create_node("bench_lockstep_probe")
    results = {}
    run(probe, results, Path(os.environ.get("TMPDIR", "/tmp")))
    print(json.dumps(results))
    probe.destroy_node()
    rclpy.shutdown()
