#!/usr/bin/env bash
# Installs the Debian packages tridem needs that are missing; installs nothing when all are there.
# Run as root (or with sudo available). Used by `make demo` and `make test`.
set -euo pipefail

packages=(
  g++ cmake ninja-build make python3 clang-format # toolchain
  libqhull-dev libeigen3-dev                    # geometry: convex hulls, eigen-decomposition
  libcli11-dev libfmt-dev nlohmann-json3-dev    # command-line tool
  libtomlplusplus-dev                           # scenario files
  libcairo2-dev pkg-config                      # PNG pictures
  python3-vtk9                                  # tests: VTK files read back by a real reader
  libgtest-dev libgmock-dev libbenchmark-dev    # tests and benchmarks
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "tridem: installing missing Debian packages: ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then sudo="sudo"; else
    echo "tridem: need root to install: ${missing[*]} (run: apt-get install ${missing[*]})" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
