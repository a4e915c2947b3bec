# vio-firmware board configuration: NVIDIA Jetson Orin Nano developer kit (6x Cortex-A78AE), a
# 752x480 mono camera on V4L2 (USB UVC or a CSI sensor exposed as /dev/video0), an ADIS16448 IMU on
# the 40-pin header's SPI0, and the on-chip CAN controller (mttcan, with an external transceiver) as
# can0, here in CAN FD mode. Every key, its type and default: docs/config.md.

sensors:
  camera:
    driver: v4l2
    device: /dev/video0
    width: 752
    height: 480
    rate_hz: 20
    pixel_format: grey8
    buffers: 6
    auto_exposure: true
  imu:
    driver: adis16448
    device: /dev/spidev0.0       # enable SPI1 on the header with jetson-io (sudo /opt/nvidia/jetson-io/jetson-io.py)
    data_ready:
      chip: gpiochip0            # tegra234-gpio; `gpioinfo` shows the line name of the header pin
      line: 105                  # the ADIS16448 DIO1 (data ready); look yours up, it differs per pin
    rate_hz: 200                 # the ADIS16448 runs at 819.2 Hz internally; its decimation gives ~204.8 Hz
    axis_map: [x, -y, -z]        # chip mounted upside down (rotated 180 deg about x)

calibration:
  camchain: camchain-imucam.yaml   # Kalibr output beside this file
  imu: imu.yaml

estimator:
  frontend:
    detector:
      max_features: 200          # the A78AE cores have headroom
  smoother:
    window_keyframes: 12

threads:
  # 6 cores: 0-1 Linux and the health thread; 2 estimator, 3 front end, 4 camera, 5 IMU + publisher.
  imu:       {cpu: 5, priority: 80}
  publisher: {cpu: 5, priority: 78}
  can_rx:    {cpu: 5, priority: 77}
  camera:    {cpu: 4, priority: 70}
  frontend:  {cpu: 3, priority: 65}
  estimator: {cpu: 2, priority: 60}
  health:    {cpu: 0, priority: 0}

can:
  interface: can0                # ip link set can0 up type can bitrate 500000 dbitrate 2000000 fd on
  bitrate: 500000
  fd: true                       # VIO_PoseFD: one 64-byte frame per pose, 8.1 % of the bus at 200 Hz
  data_bitrate: 2000000
  classic: false                 # FD only; set true to send the classic frames as well
  base_id: 0x300
  pose_rate_hz: 200

stats:
  out: /run/vio-firmware/stats.json
