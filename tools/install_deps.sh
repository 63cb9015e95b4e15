#!/usr/bin/env bash
# Installs every Debian package lvicalib needs to build, test and run.
# Idempotent: packages already present are not reinstalled, and apt is not
# touched at all when everything is there. Runs as root or through sudo.
set -euo pipefail

PACKAGES=(
  build-essential cmake ccache pkg-config
  libeigen3-dev libceres-dev libsuitesparse-dev
  libgoogle-glog-dev libgflags-dev libyaml-cpp-dev
  libpcl-dev libopencv-dev
  librosbag-storage-dev libsensor-msgs-dev libroscpp-core-dev libconsole-bridge-dev libroslz4-dev libbz2-dev
  python3-rosbag python3-sensor-msgs python3-numpy
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  libcairo2-dev fonts-dejavu-core poppler-utils chromium libsqlite3-dev libzstd-dev liblz4-dev zlib1g-dev libdeflate-dev
  libapriltag-dev
  parallel python3-yaml
  clang-14 libclang-rt-14-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
  else
    echo "install_deps: missing packages (${missing[*]}) and not root, no sudo" >&2
    exit 1
  fi
fi

echo "install_deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done"
