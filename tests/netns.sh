#!/usr/bin/env bash
# Run a command inside a private network namespace that has only loopback (multicast routed
# to lo) and a private /dev/shm, so no DDS packet can leave the host and nothing the tests
# start can disturb a live ROS graph.
#
# Signals: SIGINT/SIGTERM to this script (Ctrl-C, kill) are passed on as SIGTERM to every
# process inside, and the script waits until all of them have exited (a node finishes its
# recording); only then does the namespace end. Whatever is still inside after
# HALF_CAR_STOP_TIMEOUT seconds (default 30) is killed, so nothing outlives the script.
# Usage: tests/netns.sh COMMAND [ARGS...]
#
# A door for a ROS CLI started later (launch_scripts/attach.sh): with HALF_CAR_NETNS_NAME=NAME
# the namespace's first process is named in the file NAME of `tests/netns.sh --doors` (a folder
# of $XDG_RUNTIME_DIR, or of ${TMPDIR:-/tmp} without it, ours alone: mode 700) while the
# namespace lives: its PID, start time and network namespace, so that a door left behind (a
# SIGKILL) never leads into another process's namespaces. `tests/netns.sh --door-pid NAME`
# prints the PID of an open door (exit 1 when there is none).
set -euo pipefail
if [ -n "${XDG_RUNTIME_DIR:-}" ]; then doors="$XDG_RUNTIME_DIR/half_car/netns"; else doors="${TMPDIR:-/tmp}/half_car-$(id -u)/netns"; fi
if [ "${1:-}" = "--doors" ]; then echo "$doors"; exit 0; fi

valid_name() { [[ "$1" =~ ^[A-Za-z0-9._-]+$ ]] && [ "$1" != . ] && [ "$1" != .. ]; }
# "PID START NETNS" of a live process, as a door holds it.
identity() {
  local stat start
  stat="$(cat "/proc/$1/stat" 2>/dev/null)" || return 1
  start="$(echo "${stat##*) }" | cut -d' ' -f20)"
  echo "$1 $start $(readlink "/proc/$1/ns/net" 2>/dev/null)"
}
door_pid() {   # NAME: the PID behind an open door, if the very process that made it still runs
  local want pid
  valid_name "$1" && [ -f "$doors/$1" ] && [ ! -L "$doors/$1" ] || return 1
  want="$(cat "$doors/$1" 2>/dev/null)" || return 1
  pid="${want%% *}"
  [[ "$pid" =~ ^[0-9]+$ ]] && [ "$(identity "$pid")" = "$want" ] || return 1
  # A namespace of its own, never the caller's (the host's).
  [ "${want##* }" != "$(readlink /proc/self/ns/net)" ] || return 1
  echo "$pid"
}
if [ "${1:-}" = "--door-pid" ]; then door_pid "${2:-}"; exit; fi
safe_dir() {   # create DIR (mode 700) or accept it only if it is ours alone and no symlink
  local d="$1"
  mkdir -p -m 700 "$d" 2>/dev/null || true
  [ -d "$d" ] && [ ! -L "$d" ] && [ "$(stat -c %u "$d")" = "$(id -u)" ] && [ $(( 0$(stat -c %a "$d") & 022 )) -eq 0 ]
}
if [ -n "${HALF_CAR_NETNS_NAME:-}" ]; then
  valid_name "$HALF_CAR_NETNS_NAME" || {
    echo "netns: HALF_CAR_NETNS_NAME='$HALF_CAR_NETNS_NAME': use letters, digits, '.', '_' and '-' only" >&2; exit 2; }
  safe_dir "$(dirname "$doors")" && safe_dir "$doors" || {
    echo "netns: cannot keep the namespace's door in $doors: it must be a folder of ours alone (not a symlink, not writable by others)" >&2; exit 2; }
  if open_pid="$(door_pid "$HALF_CAR_NETNS_NAME")"; then
    echo "netns: a namespace named '$HALF_CAR_NETNS_NAME' is open already (PID $open_pid): choose another HALF_CAR_NETNS_NAME" >&2; exit 2
  fi
fi
prefix=()
[ "$(id -u)" -eq 0 ] || prefix=(unshare -r)

# The namespace's first process: sets the network up, runs the command, and on SIGTERM passes it
# on to every process of the namespace and waits for them all.
init='set -e
    ip link set lo up
    ip link set lo multicast on
    ip route add 224.0.0.0/4 dev lo
    mount -t tmpfs tmpfs /dev/shm
    export HALF_CAR_NETNS=1   # lets the Python tests check they are inside
    set +e
    others() {   # is any process but this one (and zombies) left?
      local d s
      for d in /proc/[0-9]*; do
        [ "${d#/proc/}" = "$$" ] && continue
        read -r _ _ s _ < "$d/stat" 2>/dev/null || continue
        [ "$s" != Z ] && return 0
      done
      return 1
    }
    stopping=0
    stop() { stopping=1; kill -TERM -1 2>/dev/null; }
    trap stop INT TERM HUP
    "$@" &
    child=$!
    rc=0
    while :; do
      wait "$child"; rc=$?
      kill -0 "$child" 2>/dev/null || break
    done
    if [ "$stopping" = 1 ]; then
      for _ in $(seq 1 $(( ${HALF_CAR_STOP_TIMEOUT:-30} * 10 ))); do
        others || break
        wait -n 2>/dev/null
        sleep 0.1
      done
      [ "$rc" -ge 128 ] && rc=0   # stopped on request: the command ended as asked
    fi
    exit "$rc"'

"${prefix[@]}" unshare --net --mount --pid --fork --mount-proc --kill-child=SIGKILL bash -c "$init" netns "$@" &
ns=$!
forward() {
  # unshare itself holds the signals back: tell the namespace's first process (its child).
  # (The file has no final newline, so read reports EOF even when it read the PID.)
  local first=""
  read -r first _ < "/proc/$ns/task/$ns/children" 2>/dev/null || true
  if [ -n "$first" ]; then kill -TERM "$first" 2>/dev/null || true; fi
}
# SIGHUP too (a closed terminal): the namespace stops as on Ctrl-C, recordings finished.
trap forward INT TERM HUP
door=""
if [ -n "${HALF_CAR_NETNS_NAME:-}" ]; then
  door="$doors/$HALF_CAR_NETNS_NAME"
  first=""
  for _ in $(seq 1 100); do   # until unshare has forked the namespace's first process
    read -r first _ < "/proc/$ns/task/$ns/children" 2>/dev/null || true
    [ -n "$first" ] && [ "$(readlink "/proc/$first/ns/net")" != "$(readlink /proc/self/ns/net)" ] && break
    first=""
    sleep 0.02
  done
  if [ -n "$first" ] && identity "$first" > "$door.$$" && mv -f "$door.$$" "$door"; then
    trap 'rm -f "$door"' EXIT
  else
    rm -f "$door.$$"
    echo "netns: the door '$HALF_CAR_NETNS_NAME' could not be written: attach.sh will not find this namespace" >&2
  fi
fi
rc=0
while :; do
  wait "$ns" && rc=0 || rc=$?
  kill -0 "$ns" 2>/dev/null || break
done
exit "$rc"
