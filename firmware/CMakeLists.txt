# firmware: wires drivers, estimator and CAN together; the vio-firmware executable.
