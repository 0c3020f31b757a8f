# Shared by the launch scripts: build the binaries if needed, and choose the network.
# By default everything runs inside a private loopback-only network namespace
# (tests/netns.sh), so DDS traffic never leaves this host. On a real robot network, opt out
# with HALF_CAR_HOST_NETWORK=1 (or --host-network as the first argument).
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
host_network="${HALF_CAR_HOST_NETWORK:-0}"
if [ "${1:-}" = "--host-network" ]; then host_network=1; shift; fi
script_args=("$@")

build() {
  # A no-op when up to date; on a fresh clone this builds the node (a few minutes).
  cargo build --release --quiet --bin half_car_node --bin skyhook_controller --bin bench_sleep_floor --bin bench_dds_echo >&2
}

# in_net 'shell commands' : run them with the chosen network (all in one namespace).
in_net() {
  if [ "$host_network" = "1" ]; then
    echo "launch: on the host network (HALF_CAR_HOST_NETWORK=1): DDS is visible to the whole LAN" >&2
    bash -c "$1" launch "${script_args[@]}"
  else
    bash "$here/tests/netns.sh" bash -c "$1" launch "${script_args[@]}"
  fi
}
