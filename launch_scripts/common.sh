# Shared by the launch scripts: build the binaries if needed, and choose the network.
# By default everything runs inside a private loopback-only network namespace
# (tests/netns.sh), so DDS traffic never leaves this host. On a real robot network, opt out
# with HALF_CAR_HOST_NETWORK=1 (or --host-network as the first argument).
# Either way Ctrl-C or SIGTERM to a launch script is passed on to every process it started,
# and the script returns only when they have all finished (every recording closed).
# The processes run in the caller's working folder: relative paths (--params-file my.yaml,
# record.path, road.file) and the default recordings/ folder are the caller's, as with any
# command; the benchmarks cd into the repo themselves.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export bin="$here/target/release"
host_network="${HALF_CAR_HOST_NETWORK:-0}"
if [ "${1:-}" = "--host-network" ]; then host_network=1; shift; fi
script_args=("$@")

build() {
  # A no-op when up to date; on a fresh clone this builds the node (a few minutes).
  if [ ! -x "$bin/half_car_node" ]; then
    echo "launch: building the node and its tools (the first time only: a few minutes on 2 cores) ..." >&2
  fi
  (cd "$here" && cargo build --release --bin half_car_node --bin skyhook_controller --bin bench_sleep_floor --bin bench_dds_echo >&2)
}

# in_net 'shell commands' : run them with the chosen network (all in one namespace), in place of
# the calling script (so that a signal to the script reaches them).
in_net() {
  if [ "$host_network" = "1" ]; then
    echo "launch: on the host network (HALF_CAR_HOST_NETWORK=1): DDS is visible to the whole LAN" >&2
    # Its own process group, so that a signal reaches all it starts; wait until all are gone.
    setsid bash -c "$1" launch "${script_args[@]}" &
    local group=$!
    # Until setsid has run in the child its group does not exist yet: the child's own PID
    # stands for it meanwhile (for the signal and for "still running").
    trap 'kill -TERM -- -'"$group"' 2>/dev/null || kill -TERM '"$group"' 2>/dev/null' INT TERM
    running() { kill -0 "$group" 2>/dev/null || kill -0 -- "-$group" 2>/dev/null; }
    local rc=0
    while running; do
      wait "$group" 2>/dev/null && rc=0 || rc=$?
      running && sleep 0.1
    done
    # A wait cut short by the signal says 128+signal; if the child ended meanwhile (bash reaped
    # it, so "running" is false) its own status is still there for one more wait (127: there
    # is none, the status above was the child's).
    if [ "$rc" -gt 128 ]; then
      local last=0
      wait "$group" 2>/dev/null || last=$?
      [ "$last" -ne 127 ] && rc=$last
    fi
    exit "$rc"
  else
    export HALF_CAR_NETNS_NAME="${HALF_CAR_NETNS_NAME:-$(basename "$0" .sh)-$$}"
    printf "launch: in the private network namespace '%s'; a ROS CLI reaches it with %q %q ros2 node list\n" \
      "$HALF_CAR_NETNS_NAME" "$here/launch_scripts/attach.sh" "$HALF_CAR_NETNS_NAME" >&2
    exec bash "$here/tests/netns.sh" bash -c "$1" launch "${script_args[@]}"
  fi
}
