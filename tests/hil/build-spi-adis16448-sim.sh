#!/bin/bash
# build-spi-adis16448-sim.sh: builds the project's emulated ADIS16448 SPI module
# (tests/hil/kmod/spi-adis16448-sim.c: a virtual SPI controller with the chip behind spidev and its
# DIO1/DIO2 data-ready pins as a GPIO chip) out of tree against linux-headers-<version>, for the
# qemu guest of run-guest.sh (--ko).
#
# usage: build-spi-adis16448-sim.sh OUTDIR [KERNEL_VERSION]
#   Result: OUTDIR/<version>/spi-adis16448-sim.ko (cached while newer than the source) and
#   OUTDIR/spi-adis16448-sim.ko, a link to it. Exit: 0 built or cached; 77 (skip) when the kernel
#   headers are missing; 1 build error. The work is build-hil-kmod.sh's.
set -euo pipefail
exec bash "$(cd "$(dirname "$0")" && pwd)/build-hil-kmod.sh" spi-adis16448-sim "${1:?usage: build-spi-adis16448-sim.sh OUTDIR [KERNEL_VERSION]}" "${2:-}"
