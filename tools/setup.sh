#!/usr/bin/env bash
# One idempotent setup of the rms workspace, from the package registries alone:
#   1. .venv with the exact pins of constraints.txt (ROS 2 Jazzy from pip wheels, colcon,
#      pin, casadi, mcap, rosbags, rerun-sdk, pytest, ruff ...),
#   2. the CMake path fix for the ROS wheels (their exported CMake files name the paths of
#      the machine they were built on),
#   3. a thin `ros2` launcher (run / pkg executables) when no real ros2 command exists,
#   4. `colcon build` of ros_ws into ros_ws/install.
# Each step is skipped when its inputs have not changed, so a second run takes seconds.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
python=${RMS_PYTHON:-python3.11}
venv="$root/.venv"

log() { printf '[setup] %s\n' "$*"; }
hash_of() { cat "$@" | sha256sum | cut -d' ' -f1; }

# 1. virtual environment with pinned dependencies
if [ ! -x "$venv/bin/python" ]; then
    command -v "$python" >/dev/null || { echo "setup: $python not found (need CPython 3.11)" >&2; exit 1; }
    log "creating $venv with $($python --version)"
    "$python" -m venv "$venv"
fi
deps_stamp="$venv/.rms-deps"
deps_hash=$(hash_of requirements.txt constraints.txt tools/fix_cmake_paths.py)
if [ "$(cat "$deps_stamp" 2>/dev/null)" != "$deps_hash" ]; then
    log "installing pinned dependencies (requirements.txt + constraints.txt)"
    "$venv/bin/python" -m pip install --disable-pip-version-check --no-input -q \
        -r requirements.txt -c constraints.txt
    # 2. CMake path fix
    "$venv/bin/python" tools/fix_cmake_paths.py "$venv"
    echo "$deps_hash" > "$deps_stamp"
else
    log "dependencies up to date"
fi

# 3. ros2 launcher, only when no real ros2 command is on PATH (outside this venv)
real_ros2=$(PATH=$(printf '%s' "$PATH" | tr ':' '\n' | grep -vx "$venv/bin" | paste -sd: -) \
    command -v ros2 || true)
if [ -z "$real_ros2" ]; then
    launcher=$(mktemp)
    { echo "#!$venv/bin/python"; tail -n +2 tools/ros2_launcher.py; } > "$launcher"
    if ! cmp -s "$launcher" "$venv/bin/ros2"; then
        log "installing the ros2 launcher (run, pkg executables) into $venv/bin"
        install -m 0755 "$launcher" "$venv/bin/ros2"
    fi
    rm -f "$launcher"
else
    log "using the real ros2 command at $real_ros2"
    rm -f "$venv/bin/ros2"
fi

# 4. colcon build of the workspace
build_stamp="$root/ros_ws/install/.rms-build"
build_hash=$( (cd ros_ws/src && find . -type f \( -name package.xml -o -name setup.py \
        -o -name setup.cfg -o -name CMakeLists.txt -o -name '*.msg' -o -name '*.srv' \) \
        -print0 | sort -z | xargs -0 sha256sum; \
    find "$root/config" "$root/bags" -path "$root/bags/recordings" -prune -o -type f -print \
        | sort; echo "$deps_hash") | sha256sum | cut -d' ' -f1)
if [ "$(cat "$build_stamp" 2>/dev/null)" != "$build_hash" ]; then
    log "colcon build of ros_ws"
    (
        cd ros_ws
        export AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv"
        export PATH="$venv/bin:$PATH"
        "$venv/bin/colcon" --log-base log build --symlink-install \
            --event-handlers console_cohesion- status- \
            --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$venv/bin/python" \
            -DPYTHON_EXECUTABLE="$venv/bin/python"
    )
    echo "$build_hash" > "$build_stamp"
else
    log "workspace build up to date"
fi
log "ready: source ./env.sh"
