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
doors="$(bash "$(dirname "${BASH_SOURCE[0]}")/../tests/netns.sh" --doors)"

alive() {   # a door whose first process still runs
  local pid
  pid="$(cat "$1" 2>/dev/null)" || return 1
  [[ "$pid" =~ ^[0-9]+$ ]] && [ -e "/proc/$pid/ns/net" ]
}
open_doors() {
  local d
  for d in "$doors"/*; do
    [ -e "$d" ] || continue
    if alive "$d"; then basename "$d"; else rm -f "$d"; fi
  done
}

if [ "${1:-}" = "--list" ]; then open_doors; exit 0; fi
if [ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ]; then sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0; fi
mapfile -t names < <(open_doors)
if [ $# -gt 0 ] && [ -e "$doors/$1" ]; then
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
alive "$doors/$name" || { echo "attach: namespace '$name' has ended" >&2; exit 2; }
pid="$(cat "$doors/$name")"
enter=(--target "$pid" --net --mount --pid)
if [ "$(readlink "/proc/$pid/ns/user")" != "$(readlink /proc/self/ns/user)" ]; then
  enter+=(--user --preserve-credentials)
fi
[ $# -gt 0 ] || set -- "${SHELL:-bash}"
# Inside, as the launch script's processes are (HALF_CAR_NETNS marks it for the tests' checks).
exec nsenter "${enter[@]}" env HALF_CAR_NETNS=1 "$@"
