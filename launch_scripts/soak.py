"""Soak of half_car_node (run it through launch_scripts/soak.sh, inside the netns).

The node runs at 1 kHz in wall-clock mode, recording as shipped, with an rclpy subscriber on
~/state, ~/metrics and /diagnostics. Every SOAK_SAMPLE_S (default 60) seconds one row: the
node's resident memory (VmRSS of /proc/PID/status, and its anonymous and file-backed parts; the
mean of a reading a second), the lateness of its deadlines over the
minute (the median and the worst of the per-second p50 / p99 that /diagnostics reports), the
drift (simulated minus paced wall time, last value), overruns, and how many states and metrics
the subscriber received. At the end: the growth of RSS from the first row and between the
medians of the first and the last SOAK_WINDOW_S (default 600) seconds, and the trend of each
column as the slope of a least-squares line through the rows, per hour.

Usage: python soak.py DURATION_S (default 3600)
"""

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NODE = Path(os.environ.get("HALF_CAR_NODE_BIN", ROOT / "target" / "release" / "half_car_node"))


def memory_kib(pid):
    """VmRSS and its two parts that move: RssAnon (the heap, stacks) and RssFile (the binary's
    and libraries' pages read in as their code first runs: shared, clean, not a leak)."""
    fields = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "RssAnon", "RssFile"):
            fields[key] = int(value.split()[0])
    return fields["VmRSS"], fields["RssAnon"], fields["RssFile"]


def median(xs):
    xs = sorted(xs)
    return xs[len(xs) // 2] if xs else float("nan")


def slope_per_hour(ts, ys):
    """Least-squares slope of ys against ts (seconds), per hour."""
    pts = [(t, y) for t, y in zip(ts, ys) if y == y]
    n = len(pts)
    if n < 2:
        return float("nan")
    mt = sum(t for t, _ in pts) / n
    my = sum(y for _, y in pts) / n
    sxx = sum((t - mt) ** 2 for t, _ in pts)
    sxy = sum((t - mt) * (y - my) for t, y in pts)
    return 3600.0 * sxy / sxx if sxx > 0 else float("nan")


def main():
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
    from half_car_msgs.msg import Metrics, State
    from diagnostic_msgs.msg import DiagnosticArray

    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 3600.0
    sample_s = float(os.environ.get("SOAK_SAMPLE_S", "60"))
    # A folder of its own: process ids repeat across network namespaces.
    tmp = Path(tempfile.mkdtemp(prefix="soak_", dir=os.environ.get("TMPDIR", "/tmp")))
    log = tmp / "node.log"
    rec = tmp / "node.mcap"
    extra = os.environ.get("SOAK_NODE_ARGS", "").split()
    node = subprocess.Popen([str(NODE), "--ros-args", "-p", "status_period_s:=0.0", "-p", f"record.path:={rec}", *extra],
                            stdout=subprocess.DEVNULL, stderr=open(log, "w"))
    rclpy.init()
    probe = rclpy.create_node("soak_probe")
    q = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100)
    counts = {"state": 0, "metrics": 0}
    window = []  # (p50, p99, drift, overruns) of each /diagnostics message of the current row

    def on_diag(m):
        for s in m.status:
            if s.name.endswith("plant loop"):
                kv = {v.key: v.value for v in s.values}
                window.append((float(kv["lateness_p50_s"]), float(kv["lateness_p99_s"]),
                               float(kv.get("drift_s", "nan")), int(kv["overruns_in_window"])))

    # State and metrics raw: the subscriber counts them, it does not need to decode 200 a second.
    # SOAK_SUBSCRIBE=0 leaves them unsubscribed (the node then skips those writes).
    subscribe = os.environ.get("SOAK_SUBSCRIBE", "1") != "0"
    subscribe and probe.create_subscription(State, "/half_car/state", lambda raw: counts.__setitem__("state", counts["state"] + 1), q, raw=True)
    subscribe and probe.create_subscription(Metrics, "/half_car/metrics", lambda raw: counts.__setitem__("metrics", counts["metrics"] + 1), q, raw=True)
    probe.create_subscription(DiagnosticArray, "/diagnostics", on_diag, q)

    # Memory is read every second and a row gives the mean of its readings: one reading is off
    # by up to a few hundred KiB (the node's trim once a minute hands back pages that its next
    # chunks touch again within seconds; a swing of about 10 s, probably the DDS writers'
    # caches, cleaned every 6 s), and a row a minute would read the same phase of those cycles all hour.
    memory = []  # (VmRSS, RssAnon, RssFile) KiB of the current row
    next_read = [0.0]

    def spin_until(t_end):
        while time.monotonic() < t_end:
            rclpy.spin_once(probe, timeout_sec=0.05)
            if node.poll() is not None:
                raise RuntimeError("the node exited:\n" + log.read_text()[-2000:])
            if time.monotonic() >= next_read[0]:
                memory.append(memory_kib(node.pid))
                next_read[0] = time.monotonic() + 1.0

    # Wait for the first diagnostics (node up and matched), then start the clock.
    t_wait = time.monotonic() + 30.0
    while not window and time.monotonic() < t_wait:
        spin_until(time.monotonic() + 0.2)
    assert window, "no /diagnostics from the node within 30 s"
    t0 = time.monotonic()
    window.clear()
    memory.clear()
    counts.update(state=0, metrics=0)
    rows = []
    print(f"soak: {duration:.0f} s at 1 kHz, a row every {sample_s:.0f} s (node pid {node.pid}, recording {rec})", flush=True)
    head = f"{'t [min]':>8} {'RSS [MiB]':>10} {'max':>6} {'anon':>6} {'file':>6} {'p50 med [us]':>13} {'p99 med [us]':>13} {'p99 max [us]':>13} {'drift [ms]':>11} {'overruns':>9} {'states':>7} {'metrics':>8}"
    print(head, flush=True)
    k = 0
    while True:
        k += 1
        t_row = t0 + k * sample_s
        if t_row > t0 + duration + 1e-6:
            break
        spin_until(t_row)
        w = list(window)
        window.clear()
        memory or memory.append(memory_kib(node.pid))
        rss, anon, file = (sum(m[i] for m in memory) / len(memory) for i in range(3))
        rss_max = max(m[0] for m in memory)
        memory.clear()
        row = {
            "t_s": time.monotonic() - t0,
            "rss_mib": rss / 1024.0,
            "anon_mib": anon / 1024.0,
            "file_mib": file / 1024.0,
            "rss_max_mib": rss_max / 1024.0,
            "p50_med_us": 1e6 * median([x[0] for x in w]),
            "p99_med_us": 1e6 * median([x[1] for x in w]),
            "p99_max_us": 1e6 * max((x[1] for x in w), default=float("nan")),
            "drift_ms": 1e3 * (w[-1][2] if w else float("nan")),
            "overruns": sum(x[3] for x in w),
            "states": counts["state"],
            "metrics": counts["metrics"],
        }
        counts.update(state=0, metrics=0)
        rows.append(row)
        print(f"{row['t_s'] / 60:8.1f} {row['rss_mib']:10.2f} {row['rss_max_mib']:6.2f} {row['anon_mib']:6.2f} {row['file_mib']:6.2f} {row['p50_med_us']:13.1f} {row['p99_med_us']:13.1f} "
              f"{row['p99_max_us']:13.1f} {row['drift_ms']:11.4f} {row['overruns']:9d} {row['states']:7d} {row['metrics']:8d}", flush=True)
    node.send_signal(signal.SIGTERM)
    rc = node.wait(timeout=60)
    summary = None
    for line in log.read_text(errors="replace").splitlines():
        if line.startswith("half_car_node summary: "):
            summary = json.loads(line.split(": ", 1)[1])
    ts = [r["t_s"] for r in rows]
    trend = {key: slope_per_hour(ts, [r[key] for r in rows]) for key in ("rss_mib", "anon_mib", "file_mib", "p50_med_us", "p99_med_us", "p99_max_us", "drift_ms")}
    growth = rows[-1]["rss_mib"] - rows[0]["rss_mib"] if rows else float("nan")
    peak = max((r["rss_mib"] for r in rows), default=float("nan")) - (rows[0]["rss_mib"] if rows else float("nan"))
    # One row is noisy by a few hundred KiB: a trim (once a minute) hands back pages that the
    # next chunks touch again within seconds, and a part's chunk index grows until the part
    # ends. The medians of the first and the last WINDOW_S say what grew, not where a row fell.
    window_s = min(float(os.environ.get("SOAK_WINDOW_S", "600")), duration / 2)
    first = [r for r in rows if r["t_s"] <= window_s + 1e-6]
    last = [r for r in rows if r["t_s"] >= rows[-1]["t_s"] - window_s + 1e-6] if rows else []
    windowed = {key: median([r[key] for r in last]) - median([r[key] for r in first])
                for key in ("rss_mib", "anon_mib", "file_mib")}
    print("== trend (least-squares slope over the rows, per hour)")
    print(f"RSS {trend['rss_mib'] * 1024:+.1f} KiB/h; growth first -> last row {growth * 1024:+.1f} KiB, "
          f"highest row above the first {peak * 1024:+.1f} KiB")
    print(f"RSS growth, median of the last {window_s:.0f} s minus median of the first: {windowed['rss_mib'] * 1024:+.1f} KiB "
          f"(anonymous {windowed['anon_mib'] * 1024:+.1f}, file-backed {windowed['file_mib'] * 1024:+.1f})")
    print(f"lateness p50 (median of the minute) {trend['p50_med_us']:+.2f} us/h, p99 (median) {trend['p99_med_us']:+.2f} us/h, "
          f"p99 (worst second of the minute) {trend['p99_max_us']:+.2f} us/h")
    print(f"drift {trend['drift_ms']:+.4f} ms/h (range {min(r['drift_ms'] for r in rows):+.4f} .. {max(r['drift_ms'] for r in rows):+.4f} ms)")
    # One file, or the parts of a split recording (node_0000.mcap, ...).
    recorded = sorted(tmp.glob(rec.stem + "*.mcap"))
    print(f"node exit code {rc}; recording {len(recorded)} file(s), {sum(f.stat().st_size for f in recorded) / 1e6:.1f} MB")
    if summary:
        print("node summary: " + json.dumps(summary))
    print("== JSON")
    print(json.dumps({"rows": rows, "trend_per_hour": trend, "rss_growth_mib": growth,
                      "windowed_growth_mib": windowed, "window_s": window_s, "exit_code": rc, "summary": summary}))
    if os.environ.get("SOAK_KEEP") != "1":
        for f in recorded:
            f.unlink()
    probe.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
