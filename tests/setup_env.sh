#!/usr/bin/env bash
# Install what the tests need, idempotently, into the project's own cache (.cache/venv).
# Safe to re-run: a complete venv whose requirements did not change is reused.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${HALF_CAR_VENV:-$here/.cache/venv}"
stamp="$venv/.requirements.sha256"
want="$(cat "$here/tests/requirements.txt" | sha256sum | cut -d' ' -f1)"

need_apt=()
command -v unshare >/dev/null || need_apt+=(util-linux)
command -v ip >/dev/null || need_apt+=(iproute2)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup_env: installing ${need_apt[*]} (apt)"
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}"
fi

if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup_env: creating $venv"
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --upgrade pip
  "$venv/bin/pip" install -q -r "$here/tests/requirements.txt"
  echo "$want" > "$stamp"
else
  echo "setup_env: reusing $venv"
fi
