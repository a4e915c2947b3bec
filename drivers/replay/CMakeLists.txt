# replay: EuRoC/ASL dataset reader and writer as hal::Camera / hal::Imu.
