#!/usr/bin/env bash
# Several plants in namespaces /car1 ... /carN (default 3), each on its own road seed, all in one
# private network namespace (or the host network with HALF_CAR_HOST_NETWORK=1):
#   launch_scripts/fleet.sh            # /car1/half_car, /car2/half_car, /car3/half_car
#   N=5 launch_scripts/fleet.sh -p absorber:=ines
# Extra arguments are --ros-args for every plant. Each records to its own file
# (recordings/carN_half_car_<UTC>_<pid>.mcap). Ctrl-C stops them all, and the script waits until
# every recording is closed.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
build
export N="${N:-3}"
in_net '
  pids=()
  for i in $(seq 1 "$N"); do
    "$bin"/half_car_node --ros-args -r __ns:=/car$i -p road.seed:=$i "$@" &
    pids+=($!)
  done
  trap "kill -TERM ${pids[*]} 2>/dev/null" INT TERM
  for p in "${pids[@]}"; do
    while kill -0 "$p" 2>/dev/null; do wait "$p" || true; done
  done'
