#!/usr/bin/env bash
# Run a command inside a private network namespace that has only loopback (multicast routed
# to lo) and a private /dev/shm, so no DDS packet can leave the host and nothing the tests
# start can disturb a live ROS graph. Everything left inside is killed when it ends.
# Usage: tests/netns.sh COMMAND [ARGS...]
set -euo pipefail
prefix=()
[ "$(id -u)" -eq 0 ] || prefix=(unshare -r)
exec "${prefix[@]}" unshare --net --mount --pid --fork --mount-proc --kill-child=SIGKILL \
  bash -c 'set -e
    ip link set lo up
    ip link set lo multicast on
    ip route add 224.0.0.0/4 dev lo
    mount -t tmpfs tmpfs /dev/shm
    export HALF_CAR_NETNS=1   # lets the Python tests check they are inside
    exec "$@"' netns "$@"
