#!/usr/bin/env bash
# Installs every Debian package demlab's build, tests and benchmarks need.
# Idempotent: when everything is present it only runs dpkg-query and exits (well under a second).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev
  libzmq3-dev cppzmq-dev
  libprotobuf-dev protobuf-compiler
  libhdf5-dev hdf5-tools
  libgtest-dev libgmock-dev
  libtomlplusplus-dev
  nlohmann-json3-dev libcli11-dev   # JSON and command lines
  libcpp-httplib-dev            # demlab dashboard: HTTP + Server-Sent Events
  chromium chromium-driver      # the dashboard's browser tests (headless, driven over WebDriver)
  liggghts openmpi-bin
  clang libclang-rt-14-dev
  slurm-wlm munge
  python3 python3-matplotlib python3-h5py python3-numpy
  # the services in containers (scripts/containers.sh): netavark and aardvark-dns come in the same
  # install as podman, so podman's first use picks them (service names resolve between containers);
  # netavark sets up the containers' network with iptables, which a minimal Debian lacks (without it
  # every container fails to start: "netavark: No such file or directory")
  podman runc podman-compose debootstrap netavark aardvark-dns iptables
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
