#!/usr/bin/env bash
# Run a command inside the private network namespace of a running launch script, so that a ROS
# CLI started afterwards sees its nodes (the namespace has only loopback: from outside nothing is
# visible). The launch scripts print the line to use when they start:
#   launch_scripts/attach.sh                       # a shell inside the only one running
#   launch_scripts/attach.sh plant-12345 ros2 topic list
#   launch_scripts/attach.sh --list                # the namespaces open now
# NAME is what the script printed (HALF_CAR_NETNS_NAME, default <script>-<its PID>). Without a
# NAME, and with only one namespace open, that one. Needs nsenter (util-linux); as non-root it
# enters the user namespace too, as the script made it.
set -euo pipefail
netns="$(dirname "${BASH_SOURCE[0]}")/../tests/netns.sh"
doors="$(bash "$netns" --doors)"
# An open door: the namespace's first process still runs (its PID, start time and network
# namespace as the door holds them: a door left behind leads nowhere); netns.sh checks it.
door_pid() { bash "$netns" --door-pid "$1"; }
open_doors() {
  local d
  for d in "$doors"/*; do
    [ -f "$d" ] || continue
    door_pid "$(basename "$d")" >/dev/null && basename "$d"
  done
  return 0
}

if [ "${1:-}" = "--list" ]; then open_doors; exit 0; fi
if [ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ]; then sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0; fi
mapfile -t names < <(open_doors)
if [ $# -gt 0 ] && [ -f "$doors/$1" ] && [[ "$1" =~ ^[A-Za-z0-9._-]+$ ]]; then
  name="$1"; shift
elif [ $# -gt 0 ] && ! command -v "$1" >/dev/null; then
  echo "attach: namespace '$1' is not open (open now: ${names[*]:-none}; launch_scripts/attach.sh --list)" >&2
  exit 2
elif [ ${#names[@]} -eq 1 ]; then
  name="${names[0]}"
elif [ ${#names[@]} -eq 0 ]; then
  echo "attach: no launch script's namespace is open (looked in $doors): start one, e.g. launch_scripts/plant.sh" >&2
  exit 2
else
  echo "attach: ${#names[@]} namespaces are open: name one of: ${names[*]} (launch_scripts/attach.sh NAME COMMAND...)" >&2
  exit 2
fi
pid="$(door_pid "$name")" || { echo "attach: namespace '$name' is not open (it has ended)" >&2; exit 2; }
enter=(--target "$pid" --net --mount --pid)
if [ "$(readlink "/proc/$pid/ns/user")" != "$(readlink /proc/self/ns/user)" ]; then
  enter+=(--user --preserve-credentials)
fi
[ $# -gt 0 ] || set -- "${SHELL:-bash}"
# Inside, as the launch script's processes are (HALF_CAR_NETNS marks it for the tests' checks).
exec nsenter "${enter[@]}" env HALF_CAR_NETNS=1 "$@"
