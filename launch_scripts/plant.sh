#!/usr/bin/env bash
# One plant: half_car_node on its embedded defaults (or whatever --ros-args you add), inside a
# private loopback-only network namespace unless HALF_CAR_HOST_NETWORK=1 / --host-network.
#   launch_scripts/plant.sh
#   launch_scripts/plant.sh -p absorber:=ines -p speed:=20.0
#   launch_scripts/plant.sh --params-file params/ides.yaml
# Stop with Ctrl-C (the node leaves the graph and prints its timing summary).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
build
in_net 'exec "$bin"/half_car_node --ros-args "$@"'
