# Enter the rms environment: `source ./env.sh` (bash or zsh), after `make setup`.
# Activates .venv (ROS 2 Jazzy from pip wheels) and the built workspace overlay.
# With a system ROS 2 instead, source /opt/ros/jazzy/setup.bash and ros_ws/install/setup.bash.
if [ -n "${BASH_SOURCE[0]:-}" ]; then _rms_root=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
else _rms_root=$(cd "$(dirname "$0")" && pwd); fi
if [ ! -f "$_rms_root/ros_ws/install/local_setup.sh" ]; then
    echo "env.sh: the workspace is not built; run 'make setup' first" >&2
    return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
. "$_rms_root/.venv/bin/activate"
export AMENT_PREFIX_PATH="$_rms_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$_rms_root/.venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
# colcon's overlay script (adds the rms packages to AMENT_PREFIX_PATH and PYTHONPATH)
COLCON_CURRENT_PREFIX="$_rms_root/ros_ws/install" . "$_rms_root/ros_ws/install/local_setup.sh"
export RMS_ROOT="$_rms_root"
unset _rms_root
