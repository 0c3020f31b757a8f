#!/usr/bin/env bash
# Build the repo as a ROS 2 package with colcon, the way a ROS user does (README "As a ROS package"),
# in the workspace .cache/colcon_ws (or $HALF_CAR_COLCON_WS), with the tools of the test venv
# (tests/setup_env.sh installs colcon-ros-cargo and cargo-ament-build there). Prints the install
# space. Skipped when nothing it builds or installs changed since the last good build.
#
#   src/half_car      -> the repo (package.xml, build type ament_cargo)
#   src/half_car_msgs -> msg/half_car_msgs (colcon does not look for packages inside a package)
#   build/half_car    -> the repo's cargo target dir: colcon-ros-cargo passes build/<pkg> as
#                        --target-dir, so the link lets `colcon build --cargo-args --release` reuse
#                        what `cargo build --release --bins` built instead of compiling it again.
# Needs no network once `cargo build --release` has fetched the crates (it runs in tests/netns.sh).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${HALF_CAR_VENV:-$here/.cache/venv}"
ws="${HALF_CAR_COLCON_WS:-$here/.cache/colcon_ws}"
target="$(cd "$here" && realpath -m "${CARGO_TARGET_DIR:-target}")"
install="$ws/install"

[ -x "$venv/bin/colcon" ] || { echo "colcon_ws: no colcon in $venv: run tests/setup_env.sh first" >&2; exit 1; }

# Everything the build reads, by name and content, with the tools that read it, and the release
# binaries it installs (cargo also builds them from other checkouts sharing the target dir).
stamp="$ws/.built.sha256"
inputs() {
  (cd "$here" && find package.xml Cargo.toml Cargo.lock src msg params launch_scripts launch -type f -print0 \
     | sort -z | xargs -0 sha256sum
   sha256sum "$here/tests/colcon_ws.sh"; cat "$venv/.requirements.sha256"; rustc -V; cargo -V
   echo "$target"; stat -c '%n %s %Y' "$target"/release/{half_car_node,skyhook_controller} 2>/dev/null
  ) | sha256sum | cut -d' ' -f1
}
if [ "$(cat "$stamp" 2>/dev/null)" = "$(inputs)" ] && [ -x "$install/half_car/lib/half_car/half_car_node" ]; then
  echo "colcon_ws: reusing $install" >&2
  echo "$install"
  exit 0
fi

mkdir -p "$ws/src" "$ws/build" "$target"
ln -sfn "$here" "$ws/src/half_car"
ln -sfn "$here/msg/half_car_msgs" "$ws/src/half_car_msgs"
[ -L "$ws/build/half_car" ] || rm -rf "$ws/build/half_car"
ln -sfn "$target" "$ws/build/half_car"

echo "colcon_ws: colcon build in $ws (log: $ws/build.log)" >&2
rm -f "$stamp"
# cargo-ament-build copies over what is there: start the package's install afresh, so that nothing
# removed from the repo lingers in it.
rm -rf "$install/half_car"
# The venv is the ROS prefix the interface package builds against (ament_cmake, rosidl from the wheels).
if ! (cd "$ws" && PATH="$venv/bin:$PATH" AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv" \
        "$venv/bin/colcon" build --cargo-args --release \
        --cmake-args -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release) \
        >"$ws/build.log" 2>&1; then
  tail -40 "$ws/build.log" >&2
  echo "colcon_ws: colcon build failed (log: $ws/build.log, per package: $ws/log/latest_build/)" >&2
  exit 1
fi
grep -E '^(Finished|Failed|Aborted)' "$ws/build.log" >&2 || true
inputs > "$stamp"   # after the build: it may have rebuilt the binaries
echo "$install"
