# Source this file (bash) to use the IESP workspace from a shell:  source scripts/env.sh
# It activates .venv, puts the ROS 2 Jazzy wheels (or the sourced system ROS) and the built
# workspace on the paths, and keeps DDS discovery on this machine. Where no `ros2` command exists
# (the PyPI wheels have no ros2cli), it defines a small `ros2` shell function that does
# `ros2 run PKG EXE [ARGS]` and `ros2 pkg executables [PKG]` with the very same installed executables.
# Run `make test` (or scripts/setup.sh) first.
IESP_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
IESP_VENV=${IESP_VENV:-$IESP_ROOT/.venv}
export IESP_ROOT
if [ ! -f "$IESP_VENV/bin/activate" ]; then
    echo "env.sh: $IESP_VENV does not exist: run 'make test' or scripts/setup.sh first" >&2
    return 1 2>/dev/null || exit 1
fi
# shellcheck source=/dev/null
source "$IESP_VENV/bin/activate"
if [ "${ROS_DISTRO:-}" != jazzy ]; then
    case ":${AMENT_PREFIX_PATH:-}:" in *":$IESP_VENV:"*) ;; *) export AMENT_PREFIX_PATH="$IESP_VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}";; esac
    case ":${CMAKE_PREFIX_PATH:-}:" in *":$IESP_VENV:"*) ;; *) export CMAKE_PREFIX_PATH="$IESP_VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}";; esac
fi
if [ -f "$IESP_ROOT/install/setup.bash" ]; then
    # colcon's setup scripts are not `set -u` safe: source them with nounset off, then restore it
    case $- in *u*) set +u; source "$IESP_ROOT/install/setup.bash"; set -u;; *) source "$IESP_ROOT/install/setup.bash";; esac
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}

if ! type -P ros2 >/dev/null; then
    ros2() {
        case "${1:-} ${2:-}" in
            "run "*)
                shift
                local pkg=${1:-} exe=${2:-} prefix
                [ -n "$pkg" ] && [ -n "$exe" ] || { echo "usage: ros2 run PKG EXE [ARGS...]" >&2; return 2; }
                shift 2
                prefix=$(python -c 'import sys; from ament_index_python.packages import get_package_prefix as g; print(g(sys.argv[1]))' "$pkg" 2>/dev/null) \
                    || { echo "ros2 run: package '$pkg' not found" >&2; return 1; }
                [ -x "$prefix/lib/$pkg/$exe" ] || { echo "ros2 run: no executable '$exe' in package '$pkg'" >&2; return 1; }
                "$prefix/lib/$pkg/$exe" "$@" ;;
            "pkg executables"|"pkg executables "*)
                local p d
                for d in "$IESP_ROOT"/install/*/lib/*/; do
                    p=$(basename "$d"); [ -n "${3:-}" ] && [ "$p" != "$3" ] && continue
                    for e in "$d"*; do [ -f "$e" ] && [ -x "$e" ] && echo "$p $(basename "$e")"; done
                done ;;
            *)
                echo "ros2: only 'ros2 run' and 'ros2 pkg executables' exist in this wheel-based install (ROS 2's ros2cli is not on PyPI); see README.md" >&2
                return 2 ;;
        esac
    }
fi
