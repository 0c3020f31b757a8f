#!/usr/bin/env bash
# Soak of the node: DURATION_S seconds (default 3600) at 1 kHz in wall-clock mode, recording,
# with an rclpy subscriber; a row every SOAK_SAMPLE_S (default 60) s of RSS (the mean of a reading a
# second, with its anonymous and file-backed parts), lateness, drift, overruns and messages received, then the growth of RSS
# (first to last row, and between the medians of the first and the last SOAK_WINDOW_S, default
# 600 s) and the trend of each column (least-squares slope per hour).
# Inside a private loopback-only network namespace. Prints figures.
#   launch_scripts/soak.sh 3600
#   SOAK_SAMPLE_S=10 launch_scripts/soak.sh 60        # a quick look
#   SOAK_NODE_ARGS='-p rt.priority:=50' launch_scripts/soak.sh 3600
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$here"
duration="${script_args[0]:-3600}"
bash tests/setup_env.sh >&2
build
venv="${HALF_CAR_VENV:-$here/.cache/venv}"
in_net "exec '$venv/bin/python' launch_scripts/soak.py '$duration'"
