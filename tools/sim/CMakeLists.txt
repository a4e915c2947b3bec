# sim: vio-sim, photometric visual-inertial simulator writing EuRoC datasets.
