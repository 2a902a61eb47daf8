# Shared by the scripts: install what is missing (Debian 12, as root or with sudo), then build the
# catkin workspace beside the repository, ../stereo_ga_pose_ws (its src/ links here; override with
# SGP_WORKSPACE). Sourced, not run.
set -eo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${SGP_WORKSPACE:-$(dirname "$REPO")/stereo_ga_pose_ws}"  # outside the repo: roslaunch walks package folders
export PATH="/usr/bin:$PATH"  # catkin needs Debian's python3 first (a pyenv python3 lacks catkin_pkg)
export ROS_HOME="${ROS_HOME:-$WS/ros_home}"
export POCL_CACHE_DIR="${POCL_CACHE_DIR:-$WS/pocl_cache}"  # PoCL compiles kernels into a cache

# roslaunch and rostest contact their own XML-RPC server by this machine's hostname; in a container or a
# debootstrap tree /etc/hosts often lacks it ("Unable to contact my own server"): fall back to localhost and
# say so. roslaunch also resolves the name `localhost` itself (its local machine), so a tree without any
# /etc/hosts entry for it gets one (as root), with a message; otherwise the scripts stop and say what to add.
ensure_ros_hostname() {
  if ! getent hosts localhost >/dev/null 2>&1; then
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo -n"
    if printf '127.0.0.1\tlocalhost\n::1\tlocalhost ip6-localhost ip6-loopback\n' | $sudo tee -a /etc/hosts >/dev/null 2>&1; then
      echo ">> 'localhost' did not resolve (no entry in /etc/hosts), which roslaunch needs: added" \
        "'127.0.0.1 localhost' to /etc/hosts" >&2
    else
      echo "!! 'localhost' does not resolve and roslaunch needs it: add '127.0.0.1 localhost' to /etc/hosts" >&2
      return 1
    fi
  fi
  [ -z "${ROS_HOSTNAME:-}" ] && [ -z "${ROS_IP:-}" ] || return 0
  if ! getent hosts "$(uname -n)" >/dev/null 2>&1; then
    export ROS_HOSTNAME=localhost
    echo ">> hostname '$(uname -n)' does not resolve (not in /etc/hosts): using ROS_HOSTNAME=localhost" >&2
  fi
}

# Prints the last lines of a log with a heading (for failures).
show_tail() {
  local log="$1" n="${2:-40}"
  [ -f "$log" ] || return 0
  echo "---- last $n lines of $log ----" >&2
  tail -n "$n" "$log" >&2
  echo "----" >&2
}

PACKAGES=(
  build-essential cmake pkg-config ccache clang-format python3
  catkin libnodeletlib-dev libnodeletlib-tools libcv-bridge-dev libimage-transport-dev
  libtf2-ros-dev libtf2-geometry-msgs-dev librosbag-dev python3-rostest
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  libdiagnostic-updater-dev rosbash python3-rosnode python3-rosmsg python3-sensor-msgs python3-tf2-msgs
  libgtest-dev libbenchmark-dev libyaml-cpp-dev libeigen3-dev libopencv-dev libcli11-dev nlohmann-json3-dev
  libcamera-calibration-parsers-dev libvisualization-msgs-dev libdiagnostic-msgs-dev catkin-lint python3-nose
  ros-stereo-image-proc libstereo-image-proc-dev libimage-proc-dev povray plasma-workspace-wallpapers valgrind
  libxrt-dev libxrt-utils pocl-opencl-icd ocl-icd-opencl-dev opencl-headers clinfo
  libvisp-vs-dev libvisp-robot-dev
  python3-rosbag libstd-srvs-dev ros-std-srvs python3-std-srvs python3-diagnostic-msgs python3-geometry-msgs ros-std-msgs ros-geometry-msgs ros-message-generation python3-genmsg python3-gencpp python3-genpy
)

install_deps() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    return 0
  fi
  echo ">> installing ${#missing[@]} missing Debian packages: ${missing[*]}" >&2
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# The workspace folder with its src/ link, and CCACHE set to the compiler-launcher argument when ccache exists.
prepare_workspace() {
  mkdir -p "$WS/src" "$ROS_HOME"
  ln -sfn "$REPO" "$WS/src/stereo_ga_pose"
  CCACHE=()
  command -v ccache >/dev/null && CCACHE=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  return 0
}

build() {
  prepare_workspace
  (cd "$WS" && catkin_make -j2 -DCMAKE_BUILD_TYPE=Release "${CCACHE[@]}" "$@" >"$WS/build.log" 2>&1) || {
    tail -n 60 "$WS/build.log" >&2
    echo "!! build failed; full log: $WS/build.log" >&2
    return 1
  }
  set +u
  # shellcheck disable=SC1091
  source "$WS/devel/setup.bash"
  BIN="$WS/devel/lib/stereo_ga_pose"
}
