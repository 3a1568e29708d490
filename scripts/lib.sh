# Shared by scripts/run and scripts/test: Debian packages and the build.
# shellcheck shell=bash

SEAMPILOT_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

# Everything SeamPilot builds, tests and runs with, as Debian 12 packages.
SEAMPILOT_PACKAGES=(
  cmake ninja-build g++ pkg-config
  qt6-base-dev qt6-charts-dev libqt6opengl6-dev qt6-svg-dev
  libopencv-dev libeigen3-dev libserialport-dev
  libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
)

seampilot_missing_packages() {
  local missing=() package
  for package in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q 'install ok installed'; then
      missing+=("$package")
    fi
  done
  echo "${missing[@]}"
}

# Installs what is missing when root; otherwise prints the exact command and fails.
seampilot_install_packages() {
  local missing
  missing=$(seampilot_missing_packages "$@")
  [ -z "$missing" ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "SeamPilot needs these Debian packages: $missing" >&2
    echo "Install them with:" >&2
    echo "  sudo apt-get install -y $missing" >&2
    return 1
  fi
  echo "== installing Debian packages: $missing"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q || return 1
  # shellcheck disable=SC2086
  apt-get install -y -q $missing || return 1
}

# seampilot_build BUILD_DIR BUILD_TYPE [extra cmake args...]
seampilot_build() {
  local build_dir=$1 build_type=$2
  shift 2
  local jobs
  jobs=$(nproc 2>/dev/null || echo 2)
  echo "== configuring $build_dir ($build_type)"
  cmake -S "$SEAMPILOT_ROOT" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="$build_type" "$@" || return 1
  echo "== building $build_dir with $jobs jobs"
  cmake --build "$build_dir" --parallel "$jobs" || return 1
}
