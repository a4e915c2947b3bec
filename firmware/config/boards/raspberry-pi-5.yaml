# vio-firmware board configuration: Raspberry Pi 5 (4x Cortex-A76), a 752x480 global-shutter mono
# camera on V4L2, an ICM-42688-P IMU on SPI0 with its data-ready pin on a GPIO, and an MCP2515/
# MCP2518FD CAN HAT as can0. Every key, its type and default: docs/config.md. Check a file with
#   vio-firmware --check-config /etc/vio-firmware/config.yaml
# This is the default /etc/vio-firmware/config.yaml of the .deb.

sensors:
  camera:
    driver: v4l2
    device: /dev/video0          # `v4l2-ctl --list-devices`; a udev rule can give it a fixed name
    width: 752                   # must equal the calibrated resolution (cam0 of the camchain)
    height: 480
    rate_hz: 20
    pixel_format: grey8          # grey8 | y10 | y16 | yuyv (`v4l2-ctl --list-formats-ext`)
    buffers: 4                   # mmap buffers; a frame held by the pipeline holds one
    auto_exposure: false         # fixed exposure keeps the feature tracker's brightness constant
    exposure_us: 4000            # short: motion blur at 1 m/s and 4 ms is ~4 px at 752 px width
  imu:
    driver: icm42688
    device: /dev/spidev0.0       # SPI0 CE0 (header pins 19, 21, 23, 24); dtparam=spi=on
    data_ready:
      chip: gpiochip0            # the RP1 header GPIOs (gpiochip4 on kernels before 6.6.45); `gpioinfo`
      line: 24                   # GPIO24, header pin 18: the chip's INT1
    rate_hz: 200
    axis_map: [x, y, z]          # body axes = sensor axes (chip mounted with its x forward, z up)

calibration:
  # Kalibr output, relative to this file's folder (/etc/vio-firmware/). Run kalibr_calibrate_imu_camera
  # and copy its camchain-imucam.yaml and the imu.yaml you gave it here; vio-firmware refuses to
  # start without them.
  camchain: camchain-imucam.yaml
  imu: imu.yaml

estimator:
  frontend:
    detector:
      max_features: 120          # fewer than the default 150: the A76 runs the front end ~2x slower than a laptop
  smoother:
    window_keyframes: 8
    time_budget_ms: 35

threads:
  # 4 cores: 0 = Linux and the health thread, 1 = estimator, 2 = camera, 3 = IMU + publisher (the
  # IMU-to-CAN path). Add isolcpus=1-3 nohz_full=1-3 to /boot/firmware/cmdline.txt to keep others off.
  imu:       {cpu: 3, priority: 80}
  publisher: {cpu: 3, priority: 78}
  can_rx:    {cpu: 3, priority: 77}
  camera:    {cpu: 2, priority: 70}
  frontend:  {cpu: 1, priority: 65}
  estimator: {cpu: 1, priority: 60}
  health:    {cpu: 0, priority: 0}

can:
  enabled: true
  interface: can0                # ip link set can0 up type can bitrate 1000000
  bitrate: 1000000               # informative: set on the interface, not here
  fd: false
  base_id: 0x300                 # VIO_State at 0x300 ... VIO_WheelSpeed at 0x322
  pose_rate_hz: 200              # every IMU sample: 14.9 % of a 1 Mbit/s bus with the twist frames
  twist_rate_hz: 50
  commands: true
  wheel_speed: false

logging:
  quiet: false

stats:
  out: /run/vio-firmware/stats.json   # rewritten on SIGUSR1 (systemctl kill -s USR1 vio-firmware)
  interval_s: 10
