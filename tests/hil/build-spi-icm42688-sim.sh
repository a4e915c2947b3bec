#!/bin/bash
# build-spi-icm42688-sim.sh: builds the project's emulated ICM-42688-P SPI module
# (tests/hil/kmod/spi-icm42688-sim.c: a virtual SPI controller with the chip behind spidev) out of
# tree against linux-headers-<version>, for the qemu guest of run-guest.sh (--ko).
#
# usage: build-spi-icm42688-sim.sh OUTDIR [KERNEL_VERSION]
#   Result: OUTDIR/<version>/spi-icm42688-sim.ko (cached while newer than the source) and
#   OUTDIR/spi-icm42688-sim.ko, a link to it. Exit: 0 built or cached; 77 (skip) when the kernel
#   headers are missing; 1 build error. The work is build-hil-kmod.sh's (shared with
#   build-spi-adis16448-sim.sh).
set -euo pipefail
exec bash "$(cd "$(dirname "$0")" && pwd)/build-hil-kmod.sh" spi-icm42688-sim "${1:?usage: build-spi-icm42688-sim.sh OUTDIR [KERNEL_VERSION]}" "${2:-}"
