#!/usr/bin/env bash
# Real-time mode under load: the node at 1 kHz (wall clock, not recording) for BENCH_SECONDS
# (default 30) s in four runs: idle and with a busy-loop hog on every core, each at the default
# scheduler and with rt.priority (SCHED_FIFO at BENCH_RT_PRIORITY, default 80) and
# rt.lock_memory. Prints the lateness of each run (p50 / p99 / max of the deadlines, from the
# node's own summary at exit) and what the node said about its priority. Inside the private
# loopback-only network namespace.
#   launch_scripts/bench_rt.sh
#   BENCH_SECONDS=10 launch_scripts/bench_rt.sh
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$here"
build
export BENCH_SECONDS="${BENCH_SECONDS:-30}" BENCH_RT_PRIORITY="${BENCH_RT_PRIORITY:-80}"
in_net '
set -euo pipefail
out="$(mktemp -d)"
hogs=()
stop_hogs() { for p in "${hogs[@]}"; do kill "$p" 2>/dev/null || true; done; hogs=(); }
trap stop_hogs EXIT
run() {  # run NAME HOGS RT
  local name="$1" load="$2" rt="$3" args=(-p record.enabled:=false -p status_period_s:=0.0)
  [ "$rt" = 1 ] && args+=(-p "rt.priority:=$BENCH_RT_PRIORITY" -p rt.lock_memory:=true)
  if [ "$load" = 1 ]; then
    for _ in $(seq "$(nproc)"); do (while :; do :; done) & hogs+=($!); done
  fi
  target/release/half_car_node --ros-args "${args[@]}" >"$out/$name.log" 2>&1 &
  local node=$!
  sleep "$BENCH_SECONDS"
  kill -TERM "$node"
  wait "$node" || true
  stop_hogs
  python3 - "$name" "$out/$name.log" <<"PY"
import json, sys
name, log = sys.argv[1], open(sys.argv[2]).read()
said = [l.split("]: ", 1)[-1] for l in log.splitlines() if "priority" in l.lower() or "mlockall" in l.lower()]
s = json.loads(log.split("half_car_node summary: ", 1)[1].splitlines()[0])
p50, p99, mx = (s[k] * 1e6 for k in ("lateness_p50_s", "lateness_p99_s", "lateness_max_s"))
print("%-22s p50 %8.1f us  p99 %8.1f us  max %9.1f us  overruns %6d of %d ticks" % (name, p50, p99, mx, s["overruns"], s["ticks"]))
for l in said:
    print("%-22s node: %s" % ("", l[:200]))
PY
}
echo "bench_rt: $BENCH_SECONDS s per run at 1 kHz, $(nproc) cores, hogs: one busy loop per core"
run "idle" 0 0
run "idle, rt" 0 1
run "all cores busy" 1 0
run "all cores busy, rt" 1 1
rm -rf "$out"
'
