#!/usr/bin/env bash
# Closed loop: the plant plus the example sky-hook controller (skyhook_controller), which reads
# /half_car/state and commands /half_car/actuator_force = -c_sky * corner velocity.
#   launch_scripts/closed_loop.sh                    # c_sky 2000 N s/m
#   C_SKY=4000 launch_scripts/closed_loop.sh -p absorber:=original
# Extra arguments are --ros-args for the plant. Compare body_vertical_accel_rms in the status
# lines with C_SKY=0 (controller on, zero gain). Ctrl-C stops both (the plant's recording is
# closed before the script returns).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
build
export C_SKY="${C_SKY:-2000.0}"
in_net '
  "$bin"/half_car_node --ros-args "$@" & plant=$!
  "$bin"/skyhook_controller --ros-args -p c_sky:=$C_SKY & ctrl=$!
  trap "kill -TERM $ctrl $plant 2>/dev/null" INT TERM
  while kill -0 $plant 2>/dev/null; do wait $plant || true; done
  kill -TERM $ctrl 2>/dev/null
  while kill -0 $ctrl 2>/dev/null; do wait $ctrl || true; done'
