# Kbuild file for the out-of-tree test modules (tests/hil/build-spi-icm42688-sim.sh runs
# make -C /lib/modules/<version>/build M=<dir> modules).
obj-m += spi-icm42688-sim.o
