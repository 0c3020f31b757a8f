#!/usr/bin/env bash
# Benchmark of the node (timing vs the machine's floor, latency vs an rclpy echo, sim-time
# speed, leaving the graph, lockstep vs an rclpy echo), inside a private loopback-only network namespace. Prints figures.
#   launch_scripts/bench_node.sh                  # 60 s timing run + 20 s latency run
#   BENCH_SECONDS=10 BENCH_LATENCY_SECONDS=5 launch_scripts/bench_node.sh
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$here"
bash tests/setup_env.sh >&2
build
venv="${HALF_CAR_VENV:-$here/.cache/venv}"
in_net "exec '$venv/bin/python' launch_scripts/bench_node.py"
