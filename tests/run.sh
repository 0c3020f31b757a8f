#!/usr/bin/env bash
# The one test command: installs what the tests need, builds, and runs every test
# (Rust unit/integration tests, then the Python tests inside a loopback-only namespace).
#
# Options (first; every argument after them goes to pytest):
#   --load N   run the tests beside N busy loops at normal priority, as a shared CI machine may
#              meet them (started after the build, stopped when the tests end). Use it before
#              calling a change done: `bash tests/run.sh --load 2` on a 2-core machine.
#   --python   only the Python tests (the binaries are still built); for iterating on them.
# Examples: bash tests/run.sh --load 2 --python -k hostile
#           bash tests/run.sh --python tests/python/test_node_topics.py   (paths from the repo root)
# Exit status: the failing phase's (cargo's, pytest's: 5 when no test was selected); 130 or 143
# when stopped by SIGINT or SIGTERM, which reach the running phase (and every process of the
# tests' namespace) so that nothing goes on after this script has returned.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

usage() { echo "tests/run.sh: $1 (usage: tests/run.sh [--load N] [--python] [pytest arguments...])" >&2; exit 2; }
load=0
python_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --load)
      [[ "${2:-}" =~ ^[0-9]+$ ]] || usage "--load takes a count of busy loops (0 or more), got '${2:-}'"
      load="$2"; shift 2 ;;
    --python) python_only=1; shift ;;
    --) shift; break ;;
    *) break ;;
  esac
done
# Pytest's arguments follow; one of ours among them is a mistake (it would reach pytest, or a
# misspelt --python would run the cargo tests first).
for a in "$@"; do
  case "$a" in
    --load|--python) usage "'$a' goes before the pytest arguments" ;;
  esac
done
# The Python tests' folder, unless the arguments name tests themselves (a file, a folder, a node id).
targets=(tests/python)
for a in "$@"; do
  [[ "$a" != -* && -e "${a%%::*}" ]] && targets=()
done

# A signal to this script reaches the phase that runs (each runs in its own session, so a
# terminal's Ctrl-C comes here first): cargo's whole process group, or tests/netns.sh, which
# stops every process of the namespace and waits for them (a node closes its recording). A
# phase whose script is gone, even by SIGKILL, gets a SIGTERM of its own (parent-death signal).
child=""
stopped=""
forward() { stopped=$1; [ -z "$child" ] || kill -TERM -- "-$child" 2>/dev/null || true; }
trap 'forward 130' INT
trap 'forward 143' TERM
phase() {   # run "$@" as a phase; its exit status (or this script's, if it was stopped)
  [ -z "$stopped" ] || exit "$stopped"
  setsid -w setpriv --pdeathsig TERM "$@" &
  child=$!
  [ -z "$stopped" ] || kill -TERM -- "-$child" 2>/dev/null || true   # (a signal before $child was known)
  local rc=0
  while :; do
    wait "$child" && rc=0 || rc=$?
    kill -0 "$child" 2>/dev/null || break
  done
  child=""
  [ -z "$stopped" ] || exit "$stopped"
  return "$rc"
}

phase bash tests/setup_env.sh
export HALF_CAR_VENV="${HALF_CAR_VENV:-$here/.cache/venv}"

echo "== cargo build --release"
phase cargo build --release --bins
if [ "$python_only" = 0 ]; then
  # Compiled before any load starts: the load is for the tests, not the compiler.
  phase cargo test --release --no-run -q
  phase cargo test --release --lib --no-default-features --no-run -q
fi

hogs=()
stop_hogs() {   # keeps the tests' exit status (the killed loops' 143 must not replace it)
  local rc=$?
  [ ${#hogs[@]} -eq 0 ] || { kill "${hogs[@]}" 2>/dev/null || true; wait "${hogs[@]}" 2>/dev/null || true; }
  exit "$rc"
}
trap stop_hogs EXIT
if [ "$load" -gt 0 ]; then
  for _ in $(seq "$load"); do
    # A busy loop that also ends by itself once this script is gone, even after a SIGKILL (a
    # zombie counts as gone: kill -0 would still reach it).
    bash -c 'while read -r _ _ s _ < /proc/'$$'/stat && [ "$s" != Z ]; do :; done 2>/dev/null' &
    hogs+=($!)
  done
  echo "== load: $load busy loops beside the tests (pids ${hogs[*]})"
fi

if [ "$python_only" = 0 ]; then
  echo "== cargo test --release"
  phase cargo test --release
  echo "== cargo test --release --lib --no-default-features (the library without the command line)"
  phase cargo test --release --lib --no-default-features -q
fi

echo "== python tests (private network namespace)"
phase bash tests/netns.sh "$HALF_CAR_VENV/bin/python" -m pytest -q "${targets[@]}" "$@"
