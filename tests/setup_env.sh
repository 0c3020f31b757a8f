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
command -v cmake >/dev/null || need_apt+=(cmake)
command -v c++ >/dev/null || need_apt+=(g++)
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

# Interface packages for Python, built with the ament/rosidl CMake pipeline of the wheels (as colcon
# would run it), installed into the venv prefix: half_car_msgs from msg/, and tf2_msgs (the type of
# /tf, which the registry has no wheel of) from tests/interfaces/. Each is rebuilt only when its
# sources or the venv changed.
build_interfaces() {   # NAME SOURCE_DIR PYTHON_IMPORT_CHECK
  local name="$1" src="$2" check="$3"
  local pkg_stamp="$venv/.$name.sha256"
  local pkg_want
  pkg_want="$( (cat "$stamp"; find "$src" -type f | sort | xargs cat) | sha256sum | cut -d' ' -f1)"
  if [ "$(cat "$pkg_stamp" 2>/dev/null)" = "$pkg_want" ] && "$venv/bin/python" -c "$check" 2>/dev/null; then
    echo "setup_env: reusing $name"
    return
  fi
  echo "setup_env: building $name for Python"
  local py_inc np_inc build="$here/.cache/${name}_build"
  py_inc="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
  np_inc="$("$venv/bin/python" -c 'import numpy; print(numpy.get_include())')"
  # The wheels' exported CMake targets name the wheel builder's Python include paths.
  # (None left to fix in a venv copied from a checkout that built them: grep finds nothing.)
  { grep -rlE '/opt/python/cp3[0-9]+-cp3[0-9]+' "$venv/share" --include='*.cmake' 2>/dev/null || true; } | while read -r f; do
    sed -i -E "s#/opt/python/cp3[0-9]+-cp3[0-9]+/lib/python3\.[0-9]+/site-packages/numpy/(_core|core)/include#$np_inc#g; s#/opt/python/cp3[0-9]+-cp3[0-9]+/include/python3\.[0-9]+#$py_inc#g" "$f"
  done || true  # (nothing to patch: grep finds no file and fails the pipeline)
  rm -rf "$build"
  (export CMAKE_PREFIX_PATH="$venv" AMENT_PREFIX_PATH="$venv" PATH="$venv/bin:$PATH"
   cmake -S "$src" -B "$build" -DCMAKE_INSTALL_PREFIX="$venv" -DPython3_EXECUTABLE="$venv/bin/python" \
     -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release >"$build.log" 2>&1 \
     && cmake --build "$build" -j2 >>"$build.log" 2>&1 \
     && cmake --install "$build" >>"$build.log" 2>&1) \
    || { tail -40 "$build.log"; echo "setup_env: building $name failed (log: $build.log)"; exit 1; }
  "$venv/bin/python" -c "$check" || { echo "setup_env: $name built but does not import"; exit 1; }
  echo "$pkg_want" > "$pkg_stamp"
}
build_interfaces half_car_msgs "$here/msg/half_car_msgs" "from half_car_msgs.msg import Metrics, State, RoadProfile, ActuatorForce"
build_interfaces tf2_msgs "$here/tests/interfaces/tf2_msgs" "from tf2_msgs.msg import TFMessage"

# The real Jazzy `ros2` CLI and `ros2 launch` (not on the package registries): installed from a
# folder that holds them, HALF_CAR_ROS2_TOOLS=DIR with DIR/ros2cli-jazzy/install.sh and
# DIR/launch-jazzy/install.sh (wheels built from the upstream jazzy branches). The tests that use
# them (test_launch.py, the CLI round trip of test_ros_conventions.py) skip, saying so, without.
if [ -n "${HALF_CAR_ROS2_TOOLS:-}" ]; then
  tools="$(cd "$HALF_CAR_ROS2_TOOLS" && pwd)"
  tools_stamp="$venv/.ros2_tools.sha256"
  tools_want="$( (cat "$stamp"; find "$tools/ros2cli-jazzy" "$tools/launch-jazzy" -maxdepth 1 -type f | sort | xargs sha256sum) | sha256sum | cut -d' ' -f1)"
  if [ "$(cat "$tools_stamp" 2>/dev/null)" != "$tools_want" ] || [ ! -x "$venv/bin/ros2" ]; then
    echo "setup_env: installing the ros2 CLI and ros2 launch from $tools"
    bash "$tools/ros2cli-jazzy/install.sh" "$venv"
    bash "$tools/launch-jazzy/install.sh" "$venv"
    echo "$tools_want" > "$tools_stamp"
  else
    echo "setup_env: reusing the ros2 CLI and ros2 launch"
  fi
elif [ ! -x "$venv/bin/ros2" ]; then
  echo "setup_env: no ros2 CLI / ros2 launch (set HALF_CAR_ROS2_TOOLS=DIR to install them): their tests will skip"
fi
