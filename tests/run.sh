#!/usr/bin/env bash
# The one test command: installs what the tests need, builds, and runs every test
# (Rust unit/integration tests, then the Python tests inside a loopback-only namespace).
#
# Options (before any arguments for pytest, which follow them):
#   --load N   run the tests beside N busy loops at normal priority, as a shared CI machine may
#              meet them (started after the build, stopped when the tests end). Use it before
#              calling a change done: `bash tests/run.sh --load 2` on a 2-core machine.
#   --python   only the Python tests (the binaries are still built); for iterating on them.
# Example: bash tests/run.sh --load 2 --python -k hostile
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

load=0
python_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --load)
      [[ "${2:-}" =~ ^[0-9]+$ ]] || { echo "tests/run.sh: --load takes a count of busy loops (0 or more), got '${2:-}'" >&2; exit 2; }
      load="$2"; shift 2 ;;
    --python) python_only=1; shift ;;
    *) break ;;
  esac
done

bash tests/setup_env.sh
export HALF_CAR_VENV="${HALF_CAR_VENV:-$here/.cache/venv}"

echo "== cargo build --release"
cargo build --release --bins
if [ "$python_only" = 0 ]; then
  # Compiled before any load starts: the load is for the tests, not the compiler.
  cargo test --release --no-run -q
  cargo test --release --lib --no-default-features --no-run -q
fi

hogs=()
stop_hogs() {   # keeps the tests' exit status (the killed loops' 143 must not replace it)
  local rc=$?
  [ ${#hogs[@]} -eq 0 ] || { kill "${hogs[@]}" 2>/dev/null; wait "${hogs[@]}" 2>/dev/null || true; }
  exit "$rc"
}
trap stop_hogs EXIT
if [ "$load" -gt 0 ]; then
  for _ in $(seq "$load"); do
    # A busy loop that also ends by itself once this script is gone (even after a SIGKILL).
    bash -c "while kill -0 $$ 2>/dev/null; do :; done" &
    hogs+=($!)
  done
  echo "== load: $load busy loops beside the tests (pids ${hogs[*]})"
fi

if [ "$python_only" = 0 ]; then
  echo "== cargo test --release"
  cargo test --release
  echo "== cargo test --release --lib --no-default-features (the library without the command line)"
  cargo test --release --lib --no-default-features -q
fi

echo "== python tests (private network namespace)"
bash tests/netns.sh "$HALF_CAR_VENV/bin/python" -m pytest -q tests/python "$@"
