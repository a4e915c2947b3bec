#!/usr/bin/env bash
# Install what vio-firmware's build and tests need from Debian 12's archive, and nothing else.
# Idempotent: packages already present are not touched, and apt is not called when nothing is missing.
#
#   toolchain/install-deps.sh            build + unit tests + benchmarks
#   toolchain/install-deps.sh --cross    also the arm64 cross compiler, qemu-user and mmdebstrap
#   toolchain/install-deps.sh --sanitize also clang's runtime for libFuzzer
#   toolchain/install-deps.sh --hil      also what the qemu hardware-in-loop guest needs
set -euo pipefail

# OpenCV: only the modules the code uses; libopencv-dev would pull highgui, VTK and Qt.
BUILD=(cmake ninja-build g++ make pkg-config libeigen3-dev
       libopencv-core-dev libopencv-imgproc-dev libopencv-video-dev libopencv-features2d-dev
       libopencv-calib3d-dev libopencv-imgcodecs-dev
       libgpiod-dev libhidapi-dev libyaml-cpp-dev libgtest-dev libgmock-dev libbenchmark-dev
       python3-can can-utils)  # the CAN consumer tests: vio-can-monitor (python-can) and log2asc
CROSS=(g++-aarch64-linux-gnu qemu-user-static mmdebstrap)
SANITIZE=(clang libclang-rt-14-dev)
HIL=(qemu-system-x86 linux-image-amd64 linux-headers-amd64 busybox-static can-utils v4l-utils gpiod
     iproute2 cpio kmod
     linux-source-6.1)  # gpio-sim.ko, built out of tree by tests/hil/build-gpio-sim.sh

want=("${BUILD[@]}")
for arg in "$@"; do
  case "$arg" in
    --cross) want+=("${CROSS[@]}") ;;
    --sanitize) want+=("${SANITIZE[@]}") ;;
    --hil) want+=("${HIL[@]}") ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "install-deps.sh: unknown option '$arg' (expected --cross, --sanitize or --hil)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$' || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps.sh: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
  SUDO=(sudo)
fi
echo "install-deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" apt-get update -qq
"${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
