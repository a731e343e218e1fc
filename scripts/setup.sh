#!/usr/bin/env bash
# Installs what is missing (Debian 12, as root), then configures and builds limbwave (Release,
# incremental). Sourced by the quick-start scripts; BUILD_DIR and CMAKE_ARGS may be overridden.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
# What the build uses, nothing more (libfcl-dev brings libccd-dev; Bullet's extras, GoogleMock unused).
PACKAGES=(build-essential cmake pkg-config libbullet-dev libeigen3-dev libfcl-dev libopencv-dev
          libgtest-dev libbenchmark-dev nlohmann-json3-dev libcli11-dev libyaml-cpp-dev
          pybind11-dev python3-dev python3-numpy)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] installing: ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
JOBS="${JOBS:-$(nproc)}"
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release ${CMAKE_ARGS:-}
elif [ -n "${CMAKE_ARGS:-}" ]; then
  cmake -S "$ROOT" -B "$BUILD_DIR" ${CMAKE_ARGS}
fi
cmake --build "$BUILD_DIR" -j"$JOBS"
