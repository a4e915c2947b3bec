# Kbuild file for the out-of-tree test modules. tests/hil/build-hil-kmod.sh builds one at a time
# (make -C /lib/modules/<version>/build M=<dir> modules, with a one-line Kbuild naming it); by hand,
# make -C /lib/modules/$(uname -r)/build M=$PWD modules builds both.
obj-m += spi-icm42688-sim.o
obj-m += spi-adis16448-sim.o
